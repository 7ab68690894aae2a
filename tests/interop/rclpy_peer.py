"""A ROS 2 Jazzy client (PyPI rclpy on rmw_fastrtps_cpp) looking at the
running ecosystem the way the `ros2` command-line tools do (they call these
rclpy APIs). Driven by tests/rclpy.rs; every mode is bounded by --timeout.

  ecosystem: the graph (nodes, one documented type per topic, publishers'
             QoS, subscribers compatible), echo of /clock, /arena/*,
             /robot_0/* checked against the run's records, sim time, the
             parameter services of /physics and /evolution_manager, and
             with --generated the /evolution/* and /lockstep/* topics
             decoded with the colcon-generated spatial_ee_msgs types.
  drive:     against `physics_node --demo-robots 2`: commands move the
             joints, a wrong-length command is sent (the node must drop it).
  bench:     subscribe to every /robot_<k>/joint_states for --seconds and
             print the messages received.
  intrude:   a participant without credentials on a secured run's domain:
             for --seconds it subscribes to every topic of the run and
             (unless --listen-only) publishes forged rosters, run
             outcomes and joint commands,
             then prints what it received and saw of the graph as JSON.
Prints `ok` last on success; any failed check raises (non-zero exit).
"""

import argparse
import json
import math
import os
import re
import sys
import time

import rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile,
                       ReliabilityPolicy)

JOINTS = ["neck", "spine", "fl_leg", "fl_flipper", "fr_leg", "fr_flipper",
          "bl_leg", "br_leg"]


def log(*a):
    print(*a, flush=True)


def check(cond, what):
    if not cond:
        raise AssertionError(what)


def spin_for(nodes, seconds):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        for n in nodes:
            rclpy.spin_once(n, timeout_sec=0.005)


def spin_until(nodes, pred, timeout, what):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        for n in nodes:
            rclpy.spin_once(n, timeout_sec=0.01)
        if pred():
            return
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


# ---------------------------------------------------------------- the doc --

def documented_topics(readme):
    """(topic, type, from, reliability, durability) rows of msgs/README.md."""
    rows = []
    last_qos = None
    for line in open(readme):
        m = re.match(r"\| `(/[^`]+)` \| ([^|]+) \| ([^|]+) \| ([^|]+) \|", line)
        if not m:
            continue
        topic, typ, route, qos = (g.strip() for g in m.groups())
        pkg, _, name = typ.rpartition("/")
        full = f"{pkg or 'spatial_ee_msgs'}/msg/{name}"
        if qos == "same":
            qos = last_qos
        last_qos = qos
        rel = "reliable" if qos.startswith("reliable") else "best_effort"
        dur = "transient_local" if "transient local" in qos else "volatile"
        rows.append((topic, full, route.split("->")[0].strip(), rel, dur))
    check(len(rows) >= 17, f"only {len(rows)} topic rows parsed from {readme}")
    return rows


def from_nodes(who):
    """The node names a README 'from' column stands for."""
    if who.startswith("physics"):
        return lambda n: n == "physics"
    if who.startswith("manager"):
        return lambda n: n == "evolution_manager"
    if who.startswith("controller"):
        return lambda n: n.startswith("controller_")
    raise AssertionError(f"unknown publisher '{who}' in msgs/README.md")


REL = {ReliabilityPolicy.RELIABLE: "reliable", ReliabilityPolicy.BEST_EFFORT: "best_effort"}
DUR = {DurabilityPolicy.VOLATILE: "volatile", DurabilityPolicy.TRANSIENT_LOCAL: "transient_local"}


def graph(node, args):
    want_nodes = {"physics", "evolution_manager", "bag_recorder"}
    want_nodes |= {f"controller_{k}" for k in range(args.slots)}
    want_nodes |= {f"controller_process_{p}" for p in range(args.processes)}
    rows = documented_topics(args.readme)
    expanded = []
    for topic, typ, who, rel, dur in rows:
        if "<k>" in topic:
            expanded += [(topic.replace("<k>", str(k)), typ, who, rel, dur) for k in range(args.slots)]
        else:
            expanded.append((topic, typ, who, rel, dur))

    def complete():
        names = {n for n, ns in node.get_node_names_and_namespaces()}
        topics = dict(node.get_topic_names_and_types())
        return want_nodes <= names and all(t in topics for t, *_ in expanded)

    spin_until([node], complete, args.timeout / 3, "every node and documented topic in the graph")
    spin_for([node], 1.0)
    nodes = node.get_node_names_and_namespaces()
    for name in sorted(want_nodes):
        ns = [s for n, s in nodes if n == name]
        check(ns == ["/"], f"node {name}: namespaces {ns}, want exactly ['/']")
    check(len(nodes) == len(set(nodes)), f"duplicate node names: {nodes}")
    log("nodes:", " ".join(sorted(f"{ns.rstrip('/')}/{n}" for n, ns in nodes)))
    topics = dict(node.get_topic_names_and_types())
    for t, types in topics.items():
        check(len(types) == 1, f"topic {t} has {len(types)} types: {types}")
    for topic, typ, who, rel, dur in expanded:
        check(topics[topic] == [typ], f"{topic}: types {topics[topic]}, documented {typ}")
        pubs = node.get_publishers_info_by_topic(topic)
        subs = node.get_subscriptions_info_by_topic(topic)
        check(pubs, f"{topic}: no publisher")
        is_from = from_nodes(who)
        for p in pubs:
            check(is_from(p.node_name), f"{topic}: publisher {p.node_namespace}{p.node_name}, documented from {who}")
            check(p.node_namespace == "/", f"{topic}: publisher namespace {p.node_namespace}")
            check(p.topic_type == typ, f"{topic}: publisher type {p.topic_type}")
            got = (REL.get(p.qos_profile.reliability), DUR.get(p.qos_profile.durability))
            check(got == (rel, dur), f"{topic}: {p.node_name} offers {got}, documented {(rel, dur)}")
        for s in subs:
            check(s.topic_type == typ, f"{topic}: subscriber {s.node_name} type {s.topic_type}")
            check(not s.node_name.startswith("_NODE_NAME_UNKNOWN"),
                  f"{topic}: a subscriber of no node (subscribers: {sorted(x.node_name for x in subs)}, "
                  f"endpoint gids {[bytes(x.endpoint_gid[:12]).hex() for x in subs if x.node_name.startswith('_')]}, "
                  f"publisher gids {[bytes(p.endpoint_gid[:12]).hex() + ' ' + p.node_name for p in pubs]})")
            for p in pubs:
                check(not (s.qos_profile.reliability == ReliabilityPolicy.RELIABLE
                           and p.qos_profile.reliability != ReliabilityPolicy.RELIABLE),
                      f"{topic}: {s.node_name} wants reliable, {p.node_name} offers best effort")
                check(not (s.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
                           and p.qos_profile.durability != DurabilityPolicy.TRANSIENT_LOCAL),
                      f"{topic}: {s.node_name} wants transient local, {p.node_name} offers volatile")
    log(f"graph: {len(expanded)} documented topics, each with its one documented type; "
        f"{len(topics)} topics in all, none with two types")
    # The ecosystem's nodes do not use sim time, so (as rclcpp's time source)
    # they do not subscribe to /clock, which physics publishes every step.
    clock_subs = sorted(s.node_name for s in node.get_subscriptions_info_by_topic("/clock"))
    ours = [n for n in clock_subs if n in ("physics", "evolution_manager") or n.startswith("controller")]
    check(not ours, f"/clock: subscribed by {ours}, which do not use sim time")
    for t in ["/clock", "/robot_0/joint_states", "/evolution/roster"]:
        log(f"  {t}: publishers", sorted(p.node_name for p in node.get_publishers_info_by_topic(t)),
            "subscribers", sorted(s.node_name for s in node.get_subscriptions_info_by_topic(t)))


# ------------------------------------------------------------------- echo --

def echo(node, args):
    from geometry_msgs.msg import PoseArray, Vector3Stamped
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from visualization_msgs.msg import MarkerArray
    qos = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE,
                     history=HistoryPolicy.KEEP_LAST, depth=1000)
    got = {"clock": [], "poses": [], "markers": [], "states": [], "direction": [], "sim": []}
    ns = lambda st: st.sec * 1_000_000_000 + st.nanosec
    node.create_subscription(Clock, "/clock", lambda m: got["clock"].append(ns(m.clock)), qos)
    seq = iter(range(1 << 62))  # arrival order: stamps restart every window
    node.create_subscription(PoseArray, "/arena/poses", lambda m: got["poses"].append(
        (ns(m.header.stamp), m.header.frame_id, [(p.position.x, p.position.y) for p in m.poses], next(seq))), qos)
    node.create_subscription(MarkerArray, "/arena/markers", lambda m: got["markers"].append((m, next(seq))), qos)
    node.create_subscription(JointState, "/robot_0/joint_states", lambda m: got["states"].append(
        (ns(m.header.stamp), list(m.name), list(m.position))), qos)
    node.create_subscription(Vector3Stamped, "/robot_0/direction", lambda m: got["direction"].append(
        (ns(m.header.stamp), m.vector.x, m.vector.y, m.vector.z)), qos)
    # Sim time: a second node with use_sim_time, as `ros2 run ... --ros-args
    # -p use_sim_time:=true` would start it.
    sim = Node("rclpy_sim_time", parameter_overrides=[Parameter("use_sim_time", Parameter.Type.BOOL, True)])
    sim_clock = []
    sim.create_subscription(Clock, "/clock", lambda m: sim_clock.append(ns(m.clock)), qos)
    rows_at_start = count_rows(args.run)
    end = time.monotonic() + args.echo_s
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.002)
        rclpy.spin_once(sim, timeout_sec=0.002)
        if sim_clock:
            got["sim"].append((sim.get_clock().now().nanoseconds, sim_clock[-1]))
    check(sim.get_clock().ros_time_is_active, "use_sim_time node: ROS time not active")
    # The windows seen must be in the records: wait for the generation
    # running at the end of the echo to finish.
    spin_until([node], lambda: count_rows(args.run) >= rows_at_start + 2, args.timeout / 2,
               f"two more rows in {args.run}/generations.csv")
    check_echo(got, args)
    return got


def count_rows(run):
    try:
        return sum(1 for _ in open(os.path.join(run, "generations.csv"))) - 1
    except FileNotFoundError:
        return 0


def check_echo(got, args):
    window_ns = round(args.window_s * 1e9)
    clocks = got["clock"]
    check(len(clocks) > 100, f"only {len(clocks)} /clock messages")
    # Windows: /clock restarts at the first control step of each window.
    windows, cur = [], [clocks[0]]
    for a, b in zip(clocks, clocks[1:]):
        if b < a:
            windows.append(cur)
            cur = []
        cur.append(b)
    complete = [w for w in windows[1:] if w]  # the first may have started before us
    check(complete, f"no complete window in {len(clocks)} /clock messages")
    for w in complete:
        check(w[-1] == window_ns, f"a window's last /clock is {w[-1]} ns, the window ends at {window_ns} ns")
        check(all(x < y for x, y in zip(w, w[1:])), "/clock goes back within a window")
    log(f"clock: {len(clocks)} messages, {len(complete)} complete windows, each ending at {args.window_s} s")

    # Poses against the trajectory samples of the records.
    traj = {}
    for line in open(os.path.join(args.run, "trajectories.jsonl")):
        r = json.loads(line)
        traj.setdefault(r["generation"], []).append(r["points"])
    step_ns = round(args.interval_s * 1e9)
    matched = unmatched = 0
    for stamp, frame, poses, _ in got["poses"]:
        check(frame == "arena", f"/arena/poses frame {frame}")
        if stamp % step_ns or stamp == 0:
            continue
        j = stamp // step_ns
        found = False
        for rows in traj.values():
            if len(rows) != len(poses) or any(len(r) <= j for r in rows):
                continue
            if all(math.hypot(r[j][0] - x, r[j][1] - y) < 1e-9 for r, (x, y) in zip(rows, poses)):
                found = True
                break
        matched += found
        unmatched += not found
    check(matched >= 3, f"only {matched} /arena/poses samples matched a trajectory sample ({unmatched} did not)")
    log(f"poses: {len(got['poses'])} messages, {matched} at trajectory sample times equal the records "
        f"({unmatched} from windows not yet recorded or before the first)")

    # Markers: the documented layout, robots where the poses say.
    check(got["markers"], "no /arena/markers")
    same = 0
    for m, m_seq in got["markers"]:
        ms = m.markers
        check(ms[0].action == 3, "the first marker is not DELETEALL")
        spaces = {x.ns for x in ms[1:]}
        check(spaces == {"robots", "labels", "zones", "world"} or spaces == {"robots", "labels", "world"},
              f"marker namespaces {spaces}")
        robots = sorted((x for x in ms if x.ns == "robots"), key=lambda x: x.id)
        stamp = ms[1].header.stamp.sec * 1_000_000_000 + ms[1].header.stamp.nanosec
        near = [(abs(q - m_seq), p) for s, _, p, q in got["poses"] if s == stamp]
        if near and min(near, key=lambda x: x[0])[0] <= 3:
            p = min(near, key=lambda x: x[0])[1]
            check(len(p) == len(robots), "marker and pose counts differ")
            for r, (x, y) in zip(robots, p):
                check(abs(r.pose.position.x - x) < 1e-6 and abs(r.pose.position.y - y) < 1e-6,
                      f"robot marker {r.id} at {r.pose.position.x},{r.pose.position.y}, pose {x},{y}")
            same += 1
    check(same >= 1, "no /arena/markers at the stamp of an /arena/poses")
    log(f"markers: {len(got['markers'])} arrays, {same} compared with the poses of the same step")

    check(got["states"], "no /robot_0/joint_states")
    clock_set = set(clocks)
    for stamp, names, pos in got["states"]:
        check(names == JOINTS, f"joint names {names}")
        check(len(pos) == 8 and all(math.isfinite(v) for v in pos), f"positions {pos}")
    on_clock = sum(s in clock_set for s, _, _ in got["states"])
    check(on_clock >= len(got["states"]) * 0.9, f"only {on_clock} joint_states stamps are /clock times")
    check(got["direction"], "no /robot_0/direction")
    dir_stamps = {d[0] for d in got["direction"]}
    both = sum(s in dir_stamps for s, _, _ in got["states"])
    check(both >= len(got["states"]) * 0.9, "joint_states stamps without a direction of the same stamp")
    for _, x, y, z in got["direction"]:
        check(all(math.isfinite(v) for v in (x, y, z)), "non-finite direction")
    log(f"robot_0: {len(got['states'])} joint_states (the gecko's 8 joints, stamps on /clock), "
        f"{len(got['direction'])} directions")

    sim = got["sim"]
    check(len(sim) > 100, "too few sim-time samples")
    close = sum(abs(now - last) <= 50_000_000 for now, last in sim)
    # rclpy's time source takes /clock on its own subscription: on a loaded
    # machine it lags the peer's behind by more than 50 ms of fast-running
    # sim time now and then (seen: 90-92% of samples within 50 ms with two
    # builds running, 100% on a quiet machine). The median shows it tracks.
    gaps = sorted(abs(now - last) for now, last in sim)
    check(gaps[len(gaps) // 2] <= 50_000_000, f"median sim-clock gap {gaps[len(gaps) // 2]} ns")
    check(close >= 0.8 * len(sim), f"sim clock within 50 ms of /clock in only {close} of {len(sim)} samples")
    lo, hi = min(now for now, _ in sim), max(now for now, _ in sim)
    check(0 <= lo and 0 < hi <= window_ns, f"sim time from {lo} to {hi} ns, the windows are {window_ns} ns")
    log(f"sim time: {close}/{len(sim)} samples of a use_sim_time node's clock within 50 ms of the last /clock")


# ------------------------------------------------------------- parameters --

def params(node, args):
    from rcl_interfaces.msg import Parameter as P, ParameterValue as PV, ParameterType
    from rcl_interfaces.srv import GetParameters, ListParameters, SetParameters

    def call(srv, name, req):
        c = node.create_client(srv, name)
        check(c.wait_for_service(timeout_sec=args.timeout / 6), f"service {name} not there")
        f = c.call_async(req)
        rclpy.spin_until_future_complete(node, f, timeout_sec=args.timeout / 6)
        check(f.done(), f"no answer from {name}")
        return f.result()

    for target, want, read_only in [("/physics", ["seed", "decimation", "window_duration_s", "use_sim_time"], "seed"),
                                    ("/evolution_manager", ["seed", "generations", "population", "use_sim_time"], "generations")]:
        names = call(ListParameters, f"{target}/list_parameters", ListParameters.Request()).result.names
        for w in want:
            check(w in names, f"{target}: {w} not listed in {names}")
        got = call(GetParameters, f"{target}/get_parameters", GetParameters.Request(names=["seed", "use_sim_time"])).values
        check(got[0].type == ParameterType.PARAMETER_INTEGER and got[0].integer_value == args.seed,
              f"{target}: seed {got[0]}")
        check(got[1].type == ParameterType.PARAMETER_BOOL and not got[1].bool_value, f"{target}: use_sim_time {got[1]}")
        req = SetParameters.Request(parameters=[
            P(name=read_only, value=PV(type=ParameterType.PARAMETER_INTEGER, integer_value=7)),
            P(name="use_sim_time", value=PV(type=ParameterType.PARAMETER_BOOL, bool_value=False))])
        res = call(SetParameters, f"{target}/set_parameters", req).results
        check(not res[0].successful and "read-only" in res[0].reason, f"{target}: set {read_only}: {res[0]}")
        check(res[1].successful, f"{target}: set use_sim_time false refused: {res[1].reason}")
        log(f"parameters {target}: {len(names)} listed, seed={args.seed}; set {read_only} refused: {res[0].reason!r}; "
            f"set use_sim_time accepted")

    # use_sim_time turned on while running: the node subscribes to /clock
    # then, as rclcpp's time source does (it did not before: see graph()).
    def sim_time(on):
        req = SetParameters.Request(parameters=[
            P(name="use_sim_time", value=PV(type=ParameterType.PARAMETER_BOOL, bool_value=on))])
        res = call(SetParameters, "/evolution_manager/set_parameters", req).results
        check(res[0].successful, f"/evolution_manager: set use_sim_time {on} refused: {res[0].reason}")

    before = len(node.get_subscriptions_info_by_topic("/clock"))
    sim_time(True)
    spin_until([node], lambda: len(node.get_subscriptions_info_by_topic("/clock")) > before, args.timeout / 6,
               "a /clock subscriber once /evolution_manager has use_sim_time true")
    sim_time(False)
    log(f"use_sim_time true on /evolution_manager: /clock subscribers {before} -> "
        f"{len(node.get_subscriptions_info_by_topic('/clock'))}")


# ------------------------------------------------- generated custom types --

def generated(node, args):
    from spatial_ee_msgs.msg import (ControllersReady, GenerationStats, Genome, LockstepCommands,
                                     LockstepStates, Roster, WindowEnd, WindowStart)
    evo = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                     history=HistoryPolicy.KEEP_LAST, depth=64)
    fast = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE,
                      history=HistoryPolicy.KEEP_LAST, depth=100)
    got = {}
    for typ, topic, q in [(Roster, "/evolution/roster", evo), (ControllersReady, "/evolution/controllers_ready", evo),
                          (WindowStart, "/evolution/window_start", evo), (WindowEnd, "/evolution/window_end", evo),
                          (Genome, "/evolution/genomes", evo), (GenerationStats, "/evolution/generation", evo),
                          (LockstepStates, "/lockstep/states", fast), (LockstepCommands, "/lockstep/commands", fast)]:
        got[topic] = []
        node.create_subscription(typ, topic, lambda m, t=topic: got[t].append(m), q)
    spin_until([node], lambda: all(got.values()), args.timeout / 3,
               "a message on every /evolution/ and /lockstep/ topic: " + str({t: len(v) for t, v in got.items()}))
    roster = got["/evolution/roster"][-1]
    check(len(roster.ids) >= args.slots, f"roster ids {list(roster.ids)}")
    states = got["/lockstep/states"][-1]
    cmds = got["/lockstep/commands"][-1]
    check(len(cmds.data) == 8 * len(cmds.slots) and all(math.isfinite(v) for v in cmds.data),
          f"lockstep commands: {len(cmds.data)} targets for slots {list(cmds.slots)}")
    check(states.joints == 8 and len(states.position) == 8 * len(states.direction_x),
          f"lockstep states: {states.joints} joints, {len(states.position)} positions")
    gen = got["/evolution/generation"][-1]
    rows = open(os.path.join(args.run, "generations.csv")).read().splitlines()
    header = rows[0].split(",")
    by_gen = {int(r.split(",")[0]): r.split(",") for r in rows[1:]}
    row = by_gen.get(gen.generation)
    check(row is not None, f"GenerationStats of generation {gen.generation} not in the records")
    check(int(row[header.index("population")]) == gen.population, "GenerationStats population differs from the records")
    log(f"generated types: {', '.join(f'{t} x{len(v)}' for t, v in got.items())}; "
        f"GenerationStats {gen.generation} population {gen.population} as recorded")


# ------------------------------------------------------------------ drive --

def drive(node, args):
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    qos = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE,
                     history=HistoryPolicy.KEEP_LAST, depth=1)
    states = []
    node.create_subscription(JointState, "/robot_0/joint_states", lambda m: states.append(list(m.position)), qos)
    pub = node.create_publisher(Float64MultiArray, "/robot_0/joint_commands", qos)
    spin_until([node], lambda: len(states) > 5 and pub.get_subscription_count() > 0, args.timeout / 3,
               "joint states and the physics node's command subscription")
    target = [0.4, -0.4, 0.6, -0.6, 0.6, -0.6, 0.5, -0.5]
    start = states[-1]
    err0 = sum(abs(a - b) for a, b in zip(start, target)) / 8
    end = time.monotonic() + 3.0
    while time.monotonic() < end:
        pub.publish(Float64MultiArray(data=target))
        spin_for([node], 0.02)
    err1 = sum(abs(a - b) for a, b in zip(states[-1], target)) / 8
    check(err1 < 0.5 * err0 and err1 < 0.3, f"joints did not follow: mean |error| {err0:.3f} -> {err1:.3f} rad")
    log(f"command applied: mean |target - position| {err0:.3f} -> {err1:.3f} rad")
    n = len(states)
    for _ in range(5):
        pub.publish(Float64MultiArray(data=[0.1, 0.2, 0.3]))
        spin_for([node], 0.05)
    spin_for([node], 1.0)
    check(len(states) > n + 10, "no joint states after the wrong-length command: the node stopped")
    log(f"wrong-length command sent 5 times; {len(states) - n} joint states since: node alive")


# ------------------------------------------------------------------ bench --

def bench(node, args):
    from sensor_msgs.msg import JointState
    qos = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE,
                     history=HistoryPolicy.KEEP_LAST, depth=1)
    count = [0]
    for k in range(args.slots):
        node.create_subscription(JointState, f"/robot_{k}/joint_states", lambda m: count.__setitem__(0, count[0] + 1), qos)
    spin_until([node], lambda: all(node.count_publishers(f"/robot_{k}/joint_states") for k in range(args.slots)),
               args.timeout / 3, "joint_states publishers")
    print("ready", flush=True)
    # Counts until stdin says `stop`; every line read (`mark`, `stop`) is
    # answered with the count so far.
    import select
    end = time.monotonic() + args.seconds
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.002)
        if select.select([sys.stdin], [], [], 0)[0]:
            line = sys.stdin.readline().strip()
            print(json.dumps({"received": count[0]}), flush=True)
            if line in ("stop", ""):
                return


# ---------------------------------------------------------------- intrude --

def intrude(node, args):
    from geometry_msgs.msg import PoseArray, Vector3Stamped
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from spatial_ee_msgs.msg import (ControllersReady, EvalRequest, EvalResult, GenerationStats, Genome,
                                     LockstepCommands, LockstepStates, Roster, WindowEnd, WindowStart)
    from std_msgs.msg import Float64MultiArray, String
    evo = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                     history=HistoryPolicy.KEEP_LAST, depth=64)
    fast = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE,
                      history=HistoryPolicy.KEEP_LAST, depth=1)
    topics = [(Clock, "/clock", fast), (PoseArray, "/arena/poses", fast),
              (LockstepStates, "/lockstep/states", fast), (LockstepCommands, "/lockstep/commands", fast),
              (Roster, "/evolution/roster", evo), (ControllersReady, "/evolution/controllers_ready", evo),
              (WindowStart, "/evolution/window_start", evo), (WindowEnd, "/evolution/window_end", evo),
              (EvalRequest, "/evolution/eval_request", evo), (EvalResult, "/evolution/eval_result", evo),
              (Genome, "/evolution/genomes", evo), (GenerationStats, "/evolution/generation", evo),
              (String, "/evolution/config", evo)]
    for k in range(args.slots):
        topics += [(JointState, f"/robot_{k}/joint_states", fast), (Vector3Stamped, f"/robot_{k}/direction", fast),
                   (Float64MultiArray, f"/robot_{k}/joint_commands", fast)]
    got = {t: 0 for _, t, _ in topics}
    forged_targets = [1.0] * 8

    def ours(t, m):
        """A sample this peer forged itself (its own subscriptions get them)."""
        if t == "/evolution/roster":
            return m.window_seq >= 10**6
        if t == "/evolution/generation":
            return m.outcome == "completed" and m.population == 1
        if t == "/lockstep/commands":
            return list(m.slots) == [0] and list(m.data) == forged_targets
        if t.endswith("/joint_commands"):
            return list(m.data) == forged_targets
        return False

    def count(t, m):
        if not ours(t, m):
            got[t] += 1
    for typ, t, q in topics:
        node.create_subscription(typ, t, lambda m, t=t: count(t, m), q)
    if not args.listen_only:
        roster_pub = node.create_publisher(Roster, "/evolution/roster", evo)
        outcome_pub = node.create_publisher(GenerationStats, "/evolution/generation", evo)
        command_pubs = [node.create_publisher(Float64MultiArray, f"/robot_{k}/joint_commands", fast)
                        for k in range(args.slots)]
        lockstep_pub = node.create_publisher(LockstepCommands, "/lockstep/commands", fast)
    sent = 0
    seen_topics, seen_nodes = set(), set()
    me = node.get_name()
    end = time.monotonic() + args.seconds
    last = 0.0
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.01)
        now = time.monotonic()
        if now - last < 0.05:
            continue
        last = now
        if not args.listen_only:
            roster_pub.publish(Roster(generation=sent, window_seq=10**6 + sent, duration_s=1.0, ids=[7],
                                      genomes=["{}"], x=[0.0], y=[0.0], yaw=[0.0], zone=[-1]))
            outcome_pub.publish(GenerationStats(generation=sent, population=1, outcome="completed"))
            for pub in command_pubs:
                pub.publish(Float64MultiArray(data=forged_targets))
            lockstep_pub.publish(LockstepCommands(slots=[0], data=forged_targets))
            sent += 3 + len(command_pubs)
        # What the graph shows: topics with an endpoint of another
        # participant, and nodes not this one.
        for name, _ in node.get_topic_names_and_types():
            infos = node.get_publishers_info_by_topic(name) + node.get_subscriptions_info_by_topic(name)
            if any(i.node_name != me for i in infos):
                seen_topics.add(name)
        for name, ns in node.get_node_names_and_namespaces():
            if name != me:
                seen_nodes.add(ns.rstrip("/") + "/" + name)
    print(json.dumps({"received": {t: n for t, n in got.items() if n}, "sent": sent,
                      "topics_seen": sorted(seen_topics), "nodes_seen": sorted(seen_nodes)}), flush=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("mode", choices=["ecosystem", "drive", "bench", "intrude"])
    ap.add_argument("--timeout", type=float, default=120)
    ap.add_argument("--readme", default="msgs/README.md")
    ap.add_argument("--slots", type=int, default=2)
    ap.add_argument("--processes", type=int, default=2)
    ap.add_argument("--run", default="")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--window-s", type=float, default=1.0)
    ap.add_argument("--interval-s", type=float, default=1.0)
    ap.add_argument("--echo-s", type=float, default=8.0)
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--generated", action="store_true")
    ap.add_argument("--listen-only", action="store_true", help="intrude: publish nothing")
    args = ap.parse_args()
    started = time.monotonic()
    rclpy.init()
    node = Node("rclpy_peer")
    try:
        if args.mode == "ecosystem":
            graph(node, args)
            params(node, args)
            if args.generated:
                generated(node, args)
            echo(node, args)
        elif args.mode == "drive":
            drive(node, args)
        elif args.mode == "intrude":
            intrude(node, args)
        else:
            bench(node, args)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    check(time.monotonic() - started < args.timeout, "over the time limit")
    print("ok", flush=True)


if __name__ == "__main__":
    try:
        main()
    except AssertionError as e:
        print(f"FAILED: {e}", flush=True)
        sys.exit(1)
