"""A minimal external controller: an rclpy (ROS 2 Jazzy) node that drives
one arena slot of a running ecosystem in lockstep, with the open-loop sine
gait of the config's `slots.gait` (configs/README.md):

    target_j(t) = amplitude * sin(tau * frequency * t + phase_j)

t is the stamp of the joint state answered, in seconds (nanoseconds / 1e9),
the same formula and the same IEEE operations as `spatial-ee run` with
`slots.open_loop: [K]`, so the robot walks exactly the same path.

    bash launch_scripts/ecosystem.sh configs/quickstart.yaml --external-slot 1 &
    source launch_scripts/ros2_env.sh      # rclpy and the run's ROS_DOMAIN_ID
    python examples/external_controller.py --slot 1

To drive the robot with your own controller, keep everything but the line
that fills `cmd.data` in `on_state`: it gets the robot's joint positions
and velocities in `msg` (sensor_msgs/JointState, the joints in actuator
order) and must answer with 8 joint targets in radians. Read
`/robot_<K>/direction` (geometry_msgs/Vector3Stamped) too if your
controller needs the direction inputs.

The protocol (msgs/README.md, "External slots"): every
`/robot_<K>/joint_states` the physics node sends is one control step; answer
it with one std_msgs/Float64MultiArray on `/robot_<K>/joint_commands`: 8
targets in actuator order, and the step's stamp as a second layout dimension
labelled `stamp` (size = stamp.sec, stride = stamp.nanosec). The physics
node waits for that answer before it steps (its command timeout applies).

Prints `ready` once its endpoints exist, a line per answered window-start
(stamp 0), and on SIGINT/SIGTERM the number of commands sent, then exits 0.
tests/rclpy.rs runs it and checks that the run's records equal those of
the same gait in process; --timeout bounds its life.
"""

import argparse
import math
import signal
import sys
import time

import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

JOINTS = 8


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--slot", type=int, required=True, help="the arena slot K to drive")
    ap.add_argument("--amplitude", type=float, default=0.5, help="rad (slots.gait.amplitude_rad)")
    ap.add_argument("--frequency", type=float, default=1.0, help="Hz (slots.gait.frequency_hz)")
    ap.add_argument("--phase", type=str, default=None,
                    help="8 comma-separated phases, rad (slots.gait.phase_rad; default j * pi/2)")
    ap.add_argument("--timeout", type=float, default=600.0, help="exit after this many seconds")
    args = ap.parse_args()
    phase = ([float(p) for p in args.phase.split(",")] if args.phase
             else [j * (math.pi / 2) for j in range(JOINTS)])
    if len(phase) != JOINTS:
        sys.exit(f"--phase needs {JOINTS} values, got {len(phase)}")

    rclpy.init()
    # Any node name will do: the physics node takes slot K's commands from
    # the first participant that answers it (msgs/README.md).
    node = Node(f"external_gait_{args.slot}")
    # The QoS of the robot topics (msgs/README.md): reliable, volatile.
    qos = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE,
                     history=HistoryPolicy.KEEP_LAST, depth=1)
    pub = node.create_publisher(Float64MultiArray, f"/robot_{args.slot}/joint_commands", qos)
    sent = [0]

    # One control step: a joint state in, one command out, carrying the
    # state's stamp so the physics node knows which step it answers.
    def on_state(msg):
        stamp = msg.header.stamp
        t = (stamp.sec * 1_000_000_000 + stamp.nanosec) / 1e9
        cmd = Float64MultiArray()
        cmd.layout.dim = [
            MultiArrayDimension(label="joints", size=JOINTS, stride=JOINTS),
            MultiArrayDimension(label="stamp", size=stamp.sec, stride=stamp.nanosec),
        ]
        cmd.data = [args.amplitude * math.sin(math.tau * args.frequency * t + p) for p in phase]
        pub.publish(cmd)
        sent[0] += 1
        if stamp.sec == 0 and stamp.nanosec == 0:
            print(f"window start answered (commands so far: {sent[0]})", flush=True)

    node.create_subscription(JointState, f"/robot_{args.slot}/joint_states", on_state, qos)
    stop = [False]

    def on_signal(*_):
        stop[0] = True

    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    print("ready", flush=True)
    end = time.monotonic() + args.timeout
    while not stop[0] and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    print(f"commands sent: {sent[0]}", flush=True)
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == "__main__":
    main()
