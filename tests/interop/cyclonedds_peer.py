"""An independent ROS 2 peer (Cyclone DDS, as rmw_cyclonedds uses it) against
a running physics_node: what `ros2 topic echo`, `ros2 topic pub` and
`ros2 node list` would do, with the ROS message types written out as IDL by
hand (Cyclone cannot discover types from RustDDS).

  usage: python cyclonedds_peer.py --domain N [--timeout S]

Checks, each bounded in time: /robot_0/joint_states arrives; /clock
arrives and advances; a std_msgs/Float64MultiArray command on
/robot_0/joint_commands is applied (robot 0's commanded joints move toward
the target, robot 1's stay); ros_discovery_info lists the node `physics`.
Prints one line per check and exits non-zero on the first failure.

Cyclone DDS runs on the loopback interface only (its own default is every
interface, multicast on the default one): CYCLONEDDS_URI is set to
LOOPBACK_ONLY below unless the caller set one.
"""

import argparse
import os
import sys
import time
from dataclasses import dataclass

# Read by the Cyclone C library when the participant's domain is created,
# so it must be in the environment before that.
LOOPBACK_ONLY = (
    "<CycloneDDS><Domain><General><Interfaces>"
    '<NetworkInterface name="lo" multicast="true"/>'
    "</Interfaces><DontRoute>true</DontRoute></General></Domain></CycloneDDS>"
)
os.environ.setdefault("CYCLONEDDS_URI", LOOPBACK_ONLY)

from cyclonedds.core import Qos, Policy
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.annotations import final
import cyclonedds.idl.types as t
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration


@final
@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: t.int32
    nanosec: t.uint32


@final
@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


@final
@dataclass
class JointState(IdlStruct, typename="sensor_msgs::msg::dds_::JointState_"):
    header: Header
    name: t.sequence[str]
    position: t.sequence[t.float64]
    velocity: t.sequence[t.float64]
    effort: t.sequence[t.float64]


@final
@dataclass
class Clock(IdlStruct, typename="rosgraph_msgs::msg::dds_::Clock_"):
    clock: Time


@final
@dataclass
class MultiArrayDimension(IdlStruct, typename="std_msgs::msg::dds_::MultiArrayDimension_"):
    label: str
    size: t.uint32
    stride: t.uint32


@final
@dataclass
class MultiArrayLayout(IdlStruct, typename="std_msgs::msg::dds_::MultiArrayLayout_"):
    dim: t.sequence[MultiArrayDimension]
    data_offset: t.uint32


@final
@dataclass
class Float64MultiArray(IdlStruct, typename="std_msgs::msg::dds_::Float64MultiArray_"):
    layout: MultiArrayLayout
    data: t.sequence[t.float64]


@final
@dataclass
class Gid(IdlStruct, typename="rmw_dds_common::msg::dds_::Gid_"):
    data: t.array[t.uint8, 16]


@final
@dataclass
class NodeEntitiesInfo(IdlStruct, typename="rmw_dds_common::msg::dds_::NodeEntitiesInfo_"):
    node_namespace: str
    node_name: str
    reader_gid_seq: t.sequence[Gid]
    writer_gid_seq: t.sequence[Gid]


@final
@dataclass
class ParticipantEntitiesInfo(IdlStruct, typename="rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_"):
    gid: Gid
    node_entities_info_seq: t.sequence[NodeEntitiesInfo]


CONTROL_QOS = Qos(
    Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100)),
    Policy.Durability.Volatile,
    Policy.History.KeepLast(1),
)
GRAPH_QOS = Qos(
    Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100)),
    Policy.Durability.TransientLocal,
    Policy.History.KeepLast(1),
)


def fail(msg):
    print(f"FAIL: {msg}", flush=True)
    sys.exit(1)


def take_until(reader, deadline, accept=lambda m: True):
    while time.monotonic() < deadline:
        for m in reader.take(N=64):
            if accept(m):
                return m
        time.sleep(0.005)
    return None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--domain", type=int, required=True)
    ap.add_argument("--timeout", type=float, default=20.0)
    args = ap.parse_args()
    uri = os.environ["CYCLONEDDS_URI"]
    print("cyclonedds config: " + ("loopback-only" if uri == LOOPBACK_ONLY else uri), flush=True)
    dp = DomainParticipant(args.domain)
    deadline = time.monotonic() + args.timeout

    states = [
        DataReader(dp, Topic(dp, f"rt/robot_{k}/joint_states", JointState), qos=CONTROL_QOS) for k in (0, 1)
    ]
    clock = DataReader(dp, Topic(dp, "rt/clock", Clock), qos=CONTROL_QOS)
    command = DataWriter(dp, Topic(dp, "rt/robot_0/joint_commands", Float64MultiArray), qos=CONTROL_QOS)
    graph = DataReader(dp, Topic(dp, "ros_discovery_info", ParticipantEntitiesInfo), qos=GRAPH_QOS)

    first = take_until(states[0], deadline)
    if first is None:
        fail("no /robot_0/joint_states")
    if len(first.position) != 8 or first.name[0] != "neck":
        fail(f"unexpected JointState {first}")
    print(f"joint_states: {list(first.name)} at t={first.header.stamp.sec}.{first.header.stamp.nanosec:09d}", flush=True)

    c1 = take_until(clock, deadline)
    time.sleep(0.3)
    c2 = take_until(clock, deadline)
    if c1 is None or c2 is None:
        fail("no /clock")
    t1 = c1.clock.sec + c1.clock.nanosec * 1e-9
    t2 = c2.clock.sec + c2.clock.nanosec * 1e-9
    if not t2 > t1:
        fail(f"/clock does not advance: {t1} -> {t2}")
    print(f"clock: {t1:.3f} s -> {t2:.3f} s", flush=True)

    target = 0.6
    msg = Float64MultiArray(
        layout=MultiArrayLayout(dim=[MultiArrayDimension(label="joints", size=8, stride=8)], data_offset=0),
        data=[target] * 8,
    )
    # A malformed command first: it must be dropped, not crash the node.
    command.write(Float64MultiArray(layout=MultiArrayLayout(dim=[], data_offset=0), data=[float("nan")] * 7))
    moved = None
    while time.monotonic() < deadline:
        command.write(msg)
        time.sleep(0.02)
        s0 = take_until(states[0], time.monotonic() + 0.5)
        s1 = take_until(states[1], time.monotonic() + 0.5)
        if s0 is None or s1 is None:
            continue
        # The spine and neck move freely: robot 0 follows the command,
        # robot 1 (no command) stays near 0.
        if s0.position[1] > 0.3 * target and abs(s1.position[1]) < 0.1:
            moved = (s0.position[1], s1.position[1])
            break
    if moved is None:
        fail("robot 0 did not follow the Float64MultiArray command")
    print(f"command applied: spine robot 0 = {moved[0]:.3f}, robot 1 = {moved[1]:.3f}", flush=True)

    names = set()
    while time.monotonic() < deadline and "/physics" not in names:
        for info in graph.take(N=64):
            for n in info.node_entities_info_seq:
                ns = n.node_namespace.rstrip("/")
                names.add(f"{ns}/{n.node_name}")
        time.sleep(0.05)
    if "/physics" not in names:
        fail(f"node /physics not in the ROS graph (saw {sorted(names)})")
    print(f"nodes: {sorted(names)}", flush=True)
    print("ok", flush=True)


if __name__ == "__main__":
    main()
