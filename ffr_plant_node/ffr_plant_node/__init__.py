"""ROS 2 plant node of the flexible-spacecraft bench."""
