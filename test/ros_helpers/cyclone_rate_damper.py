"""A flight computer on Eclipse Cyclone DDS without ROS: the `cyclonedds` wheel and nothing of this repository.

What a user of another DDS vendor writes from the README's contract alone:
- ROS 2 names on the wire: topic ``rt/plant/imu`` (ROS topic ``plant/imu``) of type
  ``sensor_msgs::msg::dds_::Imu_``, topic ``rt/controller/torque`` of type
  ``geometry_msgs::msg::dds_::Vector3Stamped_``; the message structs below are the ROS ones,
  field for field (final extensibility);
- data representation XCDR1 (``DataRepresentation(use_cdrv0_representation=True)``): Fast DDS
  2.14, under ROS 2 Jazzy, reads and writes XCDR1 only and refuses an XCDR2 writer as QoS
  incompatible (policy INVALID);
- discovery: the bench's localhost discovery sends no multicast, so Cyclone must be given the
  loopback interface and 127.0.0.1 as a peer (config/cyclonedds/localhost.xml through
  ``CYCLONEDDS_URI``).

It answers every IMU sample with the rate-damping torque -K omega (clipped to +/- LIMIT per axis),
stamped with the sample's stamp and frame. Run: CYCLONEDDS_URI=file://.../localhost.xml
python cyclone_rate_damper.py --domain 7 --gain 500 --limit 50 [--best-effort]; stops on
SIGINT / SIGTERM.
"""

import argparse
import signal
import sys
from dataclasses import dataclass

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.annotations import final
from cyclonedds.idl.types import array, float64, int32, uint32
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration


@final
@dataclass
class Time(IdlStruct, typename='builtin_interfaces::msg::dds_::Time_'):
    sec: int32
    nanosec: uint32


@final
@dataclass
class Header(IdlStruct, typename='std_msgs::msg::dds_::Header_'):
    stamp: Time
    frame_id: str


@final
@dataclass
class Quaternion(IdlStruct, typename='geometry_msgs::msg::dds_::Quaternion_'):
    x: float64
    y: float64
    z: float64
    w: float64


@final
@dataclass
class Vector3(IdlStruct, typename='geometry_msgs::msg::dds_::Vector3_'):
    x: float64
    y: float64
    z: float64


@final
@dataclass
class Imu(IdlStruct, typename='sensor_msgs::msg::dds_::Imu_'):
    header: Header
    orientation: Quaternion
    orientation_covariance: array[float64, 9]
    angular_velocity: Vector3
    angular_velocity_covariance: array[float64, 9]
    linear_acceleration: Vector3
    linear_acceleration_covariance: array[float64, 9]


@final
@dataclass
class Vector3Stamped(IdlStruct, typename='geometry_msgs::msg::dds_::Vector3Stamped_'):
    header: Header
    vector: Vector3


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument('--domain', type=int, required=True)
    parser.add_argument('--gain', type=float, default=500.0, help='N m s/rad')
    parser.add_argument('--limit', type=float, default=50.0, help='N m')
    parser.add_argument('--best-effort', action='store_true')
    parser.add_argument('--xcdr2', action='store_true', help='write XCDR2 (the plant refuses it)')
    args = parser.parse_args()
    stopped = []
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda s, f: stopped.append(s))

    reliability = (Policy.Reliability.BestEffort if args.best_effort
                   else Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100)))
    qos = Qos(reliability, Policy.History.KeepLast(1000), Policy.Durability.Volatile,
              Policy.DataRepresentation(use_cdrv0_representation=True))
    writer_qos = Qos(reliability, Policy.History.KeepLast(1000), Policy.Durability.Volatile,
                     Policy.DataRepresentation(use_xcdrv2_representation=True)) if args.xcdr2 else qos
    participant = DomainParticipant(args.domain)
    reader = DataReader(participant, Topic(participant, 'rt/plant/imu', Imu), qos=qos)
    writer = DataWriter(participant, Topic(participant, 'rt/controller/torque', Vector3Stamped), qos=writer_qos)
    print('cyclone flight computer: waiting for plant/imu', flush=True)
    answered = 0
    while not stopped:
        for imu in reader.take_iter(timeout=duration(milliseconds=50)):
            w = imu.angular_velocity
            torque = [max(-args.limit, min(args.limit, -args.gain * v)) for v in (w.x, w.y, w.z)]
            writer.write(Vector3Stamped(header=imu.header, vector=Vector3(*torque)))
            answered += 1
            if stopped:
                break
    print(f'cyclone flight computer: answered {answered} IMU samples', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
