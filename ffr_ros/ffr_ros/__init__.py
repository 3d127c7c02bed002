"""What every ROS 2 node of the flexible-spacecraft bench shares.

Topic names (``topics``), QoS (``qos``), tick stamps (``stamps``), message conversions
(``convert``), the CDR bytes the loop publishes (``wire``), parameter declarations
(``node_parameters``), the life of a node process (``node_process``, ``process_tuning``,
``responder_main``) and the helpers that start bench processes (``processes``). It imports no
node package and not ``ffr_bag``, so a node that imports it loads only what it uses.
"""
