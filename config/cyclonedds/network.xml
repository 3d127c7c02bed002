<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS for a flight computer on another machine than the bench, with
     run_scenario.sh --network (ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET on the bench: Fast DDS
     announces itself by multicast on 239.255.0.1 and answers unicast). Cyclone's default
     multicast discovery meets it when both machines share a multicast-capable link; name the
     interface that faces the bench. Where multicast does not pass (a routed link, many
     virtual networks), list the bench's address as a peer (and give the bench
     ROS_STATIC_PEERS=<this machine's address>): unicast discovery then probes the participant
     ports of that host.
     Use: export CYCLONEDDS_URI=file:///path/to/config/cyclonedds/network.xml after replacing
     eth0 and 192.0.2.10 (the bench's address). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="eth0" />
      </Interfaces>
      <AllowMulticast>spdp</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="192.0.2.10" />
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
