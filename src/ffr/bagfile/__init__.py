"""rosbag2 MCAP bags without ROS: a crash-safe chunked writer, recovery of an unfinished bag,
and the bag folder's ``metadata.yaml`` (ROS 2 Jazzy, version 9).

Plain Python on the pinned ``mcap`` package (its record classes); the recorder node
(``ffr_bag.recorder``) writes through ``mcap_bag.BagWriter``, ``ffr-sim bag recover`` and the run
script use ``recovery.recover_bag``.
"""
