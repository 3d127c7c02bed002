"""The bench's topic contract: topic names, the message type of each topic, and frame ids.

Every node of the graph (plant, guidance, controller, replay) and the recorder take their
names from here, so the two ends of a topic cannot disagree. The QoS of these topics is in
``qos``, the stamps of a tick in ``stamps``, what each field of a message holds in ``convert``.
"""
from __future__ import annotations

# Default topic names (relative: they resolve in the node's namespace and can be remapped
# with `-r plant/imu:=/fc/imu`). plant/imu and plant/state carry the MEASURED hub state (the
# plant applies the scenario's sensor model); plant/true_state carries the true one, and only
# when the sensor model is not ideal (otherwise plant/state is the truth and nobody publishes it).
CLOCK_TOPIC = '/clock'
IMU_TOPIC = 'plant/imu'
STATE_TOPIC = 'plant/state'
TRUE_STATE_TOPIC = 'plant/true_state'
PANELS_TOPIC = 'plant/panels'
ENERGY_TOPIC = 'plant/energy'
APPLIED_TORQUE_TOPIC = 'plant/applied_torque'
REFERENCE_TOPIC = 'guidance/reference'
TORQUE_TOPIC = 'controller/torque'
STATUS_TOPIC = 'controller/status'
# Why the plant ended the run (completed, fault stop, intruder, ...), published once at the end.
OUTCOME_TOPIC = 'plant/outcome'
# 3D scene of the spacecraft (ffr_ros.markers), for Foxglove / RViz
MARKERS_TOPIC = 'plant/markers'

# Topic -> message type, as the recorder and the bag name them.
TOPIC_TYPES: dict[str, str] = {
    CLOCK_TOPIC: 'rosgraph_msgs/msg/Clock',
    IMU_TOPIC: 'sensor_msgs/msg/Imu',
    STATE_TOPIC: 'ffr_msgs/msg/PlantState',
    TRUE_STATE_TOPIC: 'ffr_msgs/msg/PlantState',
    PANELS_TOPIC: 'ffr_msgs/msg/PanelStates',
    ENERGY_TOPIC: 'ffr_msgs/msg/Energy',
    APPLIED_TORQUE_TOPIC: 'geometry_msgs/msg/Vector3Stamped',
    REFERENCE_TOPIC: 'ffr_msgs/msg/Reference',
    TORQUE_TOPIC: 'geometry_msgs/msg/Vector3Stamped',
    STATUS_TOPIC: 'ffr_msgs/msg/ControllerStatus',
    OUTCOME_TOPIC: 'diagnostic_msgs/msg/DiagnosticStatus',
    MARKERS_TOPIC: 'visualization_msgs/msg/MarkerArray',
}

# Frame ids: REP-103 body frame of the hub, and the inertial frame N.
BODY_FRAME_ID = 'base_link'
INERTIAL_FRAME_ID = 'inertial'
