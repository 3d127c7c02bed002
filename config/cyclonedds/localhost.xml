<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS for a flight computer on the bench's host, with the bench's default discovery
     (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST: Fast DDS sends no multicast and announces itself
     by unicast to 127.0.0.1 only). Cyclone's defaults (multicast SPDP on the first
     multicast-capable interface) never meet it, so: the loopback interface, no multicast,
     127.0.0.1 as peer, and an automatic participant index so that unicast discovery probes the
     ports of every participant on this host (the bench runs four or five).
     Use: export CYCLONEDDS_URI=file:///path/to/config/cyclonedds/localhost.xml -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo" />
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1" />
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
