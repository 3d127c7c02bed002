"""Conversions between ``ffr`` objects and the loop's ROS messages, field by field.

Every node takes the translation between ``ffr`` objects and ROS messages from here, so the two
ends of a topic cannot disagree (the topic names are in ``topics``, the stamps in ``stamps``).

The ``*_msg`` builders below are the readable definition of what each field of a message
holds. In the loop the nodes publish the same messages as bytes packed by ``wire`` (much
cheaper than building message objects); ``test/test_wire_format.py`` checks that the packed
bytes deserialize to exactly what these builders make. The builders pass floats through
``float()``: with ROS_PYTHON_CHECK_FIELDS unset an ``int`` or ``numpy`` scalar in a float64 field
is sent as garbage.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from geometry_msgs.msg import Quaternion, Vector3, Vector3Stamped
from sensor_msgs.msg import Imu

from ffr_msgs.msg import ControllerStatus, Energy, PanelState, PanelStates, PlantState
from ffr_msgs.msg import Reference as ReferenceMsg
from ffr_ros.stamps import NS_PER_S, seconds_from_stamp, stamp_from_ns

if TYPE_CHECKING:
    from collections.abc import Mapping, Sequence

    from ffr.gnc.guidance import Reference
    from ffr.plant.interface import HubState
    from ffr_ros.wire import DecodedPlantState, DecodedReference


def vector3(values: Sequence[float] | np.ndarray) -> Vector3:
    """geometry_msgs/Vector3 from three numbers."""
    x, y, z = (float(v) for v in values)
    return Vector3(x=x, y=y, z=z)


def array3(vector: Vector3) -> np.ndarray:
    """(3,) float array of a Vector3 (or Point)."""
    return np.array([vector.x, vector.y, vector.z], dtype=float)


def quaternion(q_xyzw: Sequence[float] | np.ndarray) -> Quaternion:
    """geometry_msgs/Quaternion of a scalar-last quaternion."""
    x, y, z, w = (float(v) for v in q_xyzw)
    return Quaternion(x=x, y=y, z=z, w=w)


def array4(q: Quaternion) -> np.ndarray:
    """(4,) scalar-last float array of a Quaternion."""
    return np.array([q.x, q.y, q.z, q.w], dtype=float)


def plant_state_msg(state: HubState, tick: int, t_ns: int, frame_id: str) -> PlantState:
    """ffr_msgs/PlantState of a hub state at control tick `tick`."""
    msg = PlantState()
    msg.header.stamp = stamp_from_ns(t_ns)
    msg.header.frame_id = frame_id
    msg.omega_bn_b = vector3(state.omega_BN_B)
    msg.omega_dot_bn_b = vector3(state.omega_dot_BN_B)
    msg.theta_pseudo = vector3(state.theta_pseudo)
    msg.q_bn = quaternion(state.q_BN)
    msg.tick = int(tick)
    return msg


def hub_state_from_msg(msg: PlantState) -> HubState:
    """ffr HubState of a PlantState message (time from its stamp)."""
    from ffr.plant.interface import HubState
    return HubState(
        t=seconds_from_stamp(msg.header.stamp), q_BN=array4(msg.q_bn),
        omega_BN_B=array3(msg.omega_bn_b), omega_dot_BN_B=array3(msg.omega_dot_bn_b),
        theta_pseudo=array3(msg.theta_pseudo))


def hub_state_of(decoded: DecodedPlantState) -> HubState:
    """ffr HubState of a PlantState unpacked by ``wire.decode_plant_state``."""
    from ffr.plant.interface import HubState
    return HubState(t=decoded.stamp_ns / NS_PER_S, q_BN=decoded.q_BN, omega_BN_B=decoded.omega_BN_B,
                    omega_dot_BN_B=decoded.omega_dot_BN_B, theta_pseudo=decoded.theta_pseudo)


def reference_of(decoded: DecodedReference) -> Reference:
    """ffr Reference of a Reference message unpacked by ``wire.decode_reference``."""
    from ffr.gnc.guidance import Reference
    return Reference(t=decoded.stamp_ns / NS_PER_S, omega_RN_R=decoded.omega_RN_R, theta_R=decoded.theta_R,
                     q_RN=decoded.q_RN, omega_dot_RN_R=decoded.omega_dot_RN_R, phase=decoded.phase)


def imu_msg(state: HubState, t_ns: int, frame_id: str, angle_variance: float = 0.0,
            rate_variance: float = 0.0) -> Imu:
    """sensor_msgs/Imu of the hub: attitude q_BN and body rates.

    No linear acceleration is modelled (the hub point is fixed): its covariance[0] is -1, the
    REP-145 / sensor_msgs convention for "not provided". The attitude and rate covariances are
    diagonal with the sensor model's white-noise variances (rad^2, (rad/s)^2; bias is not
    noise); 0 with ideal sensors.
    """
    msg = Imu()
    msg.header.stamp = stamp_from_ns(t_ns)
    msg.header.frame_id = frame_id
    msg.orientation = quaternion(state.q_BN)
    msg.angular_velocity = vector3(state.omega_BN_B)
    for i in (0, 4, 8):
        msg.orientation_covariance[i] = float(angle_variance)
        msg.angular_velocity_covariance[i] = float(rate_variance)
    msg.linear_acceleration_covariance[0] = -1.0
    return msg


def reference_msg(ref: Reference, tick: int, t_ns: int, frame_id: str) -> ReferenceMsg:
    """ffr_msgs/Reference of a guidance reference (NaN angles = no angle reference)."""
    msg = ReferenceMsg()
    msg.header.stamp = stamp_from_ns(t_ns)
    msg.header.frame_id = frame_id
    msg.omega_rn_r = vector3(ref.omega_RN_R)
    msg.theta_pseudo_r = vector3(ref.theta_R)
    msg.q_rn = quaternion(ref.q_RN)
    msg.omega_dot_rn_r = vector3(ref.omega_dot_RN_R)
    msg.phase = str(ref.phase)
    msg.tick = int(tick)
    return msg


def reference_from_msg(msg: ReferenceMsg) -> Reference:
    """ffr Reference of a Reference message."""
    from ffr.gnc.guidance import Reference
    return Reference(
        t=seconds_from_stamp(msg.header.stamp), omega_RN_R=array3(msg.omega_rn_r),
        theta_R=array3(msg.theta_pseudo_r), q_RN=array4(msg.q_rn),
        omega_dot_RN_R=array3(msg.omega_dot_rn_r), phase=str(msg.phase))


def torque_msg(torque_B: Sequence[float] | np.ndarray, t_ns: int, frame_id: str) -> Vector3Stamped:
    """geometry_msgs/Vector3Stamped of a body torque (N m)."""
    msg = Vector3Stamped()
    msg.header.stamp = stamp_from_ns(t_ns)
    msg.header.frame_id = frame_id
    msg.vector = vector3(torque_B)
    return msg


def status_msg(mode: str, saturated: Sequence[bool], rate_error: np.ndarray, angle_error: np.ndarray,
               torque_unsaturated_B: np.ndarray, tick: int, t_ns: int, frame_id: str) -> ControllerStatus:
    """ffr_msgs/ControllerStatus of one control tick."""
    msg = ControllerStatus()
    msg.header.stamp = stamp_from_ns(t_ns)
    msg.header.frame_id = frame_id
    msg.mode = str(mode)
    msg.saturated = [bool(s) for s in saturated]
    msg.rate_error = vector3(rate_error)
    msg.angle_error = vector3(angle_error)
    msg.torque_unsaturated_b = vector3(torque_unsaturated_B)
    msg.tick = int(tick)
    return msg


def energy_msg(energy: Mapping[str, float], t_ns: int, frame_id: str) -> Energy:
    """ffr_msgs/Energy of the plant's energy balance (J)."""
    msg = Energy()
    msg.header.stamp = stamp_from_ns(t_ns)
    msg.header.frame_id = frame_id
    msg.kinetic = float(energy['kinetic'])
    msg.elastic = float(energy['elastic'])
    msg.external_work = float(energy['external_work'])
    msg.total = float(energy['total'])
    return msg


def panels_msg(deflections_B: Mapping[str, np.ndarray], positions_N: Mapping[str, np.ndarray],
               velocities_N: Mapping[str, np.ndarray], t_ns: int, frame_id: str) -> PanelStates:
    """ffr_msgs/PanelStates: tip position, elastic deflection and velocity of each panel."""
    msg = PanelStates()
    msg.header.stamp = stamp_from_ns(t_ns)
    msg.header.frame_id = frame_id
    panels = []
    for name, deflection in deflections_B.items():
        panel = PanelState()
        panel.name = str(name)
        position = positions_N.get(name, np.zeros(3))
        panel.tip_position_n.x, panel.tip_position_n.y, panel.tip_position_n.z = (float(v) for v in position)
        panel.tip_deflection_b = vector3(deflection)
        panel.tip_velocity_n = vector3(velocities_N.get(name, np.zeros(3)))
        panels.append(panel)
    msg.panels = panels
    return msg
