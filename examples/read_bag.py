#!/usr/bin/env python3
"""Read a bag of a run with `rosbags` (PyPI, pure Python, no ROS install).

`ecosystem.sh --record BAG` writes a rosbag2 bag in MCAP storage, as ROS 2
Jazzy's `ros2 bag record` does; it stores the definition of every message
type it holds, this project's `spatial_ee_msgs` included, so a reader
needs nothing but the bag. This script lists the bag's topics, then prints
each generation's statistics (`/evolution/generation`) and where the robots
were at the end of each mating window (`/evolution/window_end`).

    bash launch_scripts/ecosystem.sh configs/quickstart.yaml --record runs/qs-bag
    python examples/read_bag.py runs/qs-bag

With `--json` it prints one JSON object instead (what tests/examples.rs
checks against the run's records).
"""

import argparse
import json
import pathlib

from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("bag", type=pathlib.Path, help="the bag folder (holds metadata.yaml)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args()

    # The standard types (std_msgs, sensor_msgs, ...) of Jazzy; the bag's own
    # definitions are added for the types the typestore lacks.
    typestore = get_typestore(Stores.ROS2_JAZZY)
    counts, generations, window_ends = {}, [], []
    with AnyReader([args.bag], default_typestore=typestore) as reader:
        for connection in reader.connections:
            counts[connection.topic] = connection.msgcount
        wanted = [c for c in reader.connections
                  if c.topic in ("/evolution/generation", "/evolution/window_end")]
        for connection, _timestamp, raw in reader.messages(connections=wanted):
            msg = reader.deserialize(raw, connection.msgtype)
            if connection.topic == "/evolution/generation":
                generations.append({"generation": int(msg.generation), "population": int(msg.population),
                                    "births": int(msg.births), "deaths": int(msg.deaths),
                                    "fitness_max": float(msg.fitness_max), "outcome": msg.outcome})
            else:
                window_ends.append({"generation": int(msg.generation), "robots": len(msg.x)})

    if args.json:
        print(json.dumps({"topics": counts, "generations": generations, "window_ends": window_ends}))
        return
    print(f"{args.bag}: {sum(counts.values())} messages on {len(counts)} topics")
    for topic, n in sorted(counts.items()):
        print(f"  {topic}: {n}")
    for g in generations:
        end = f", outcome {g['outcome']}" if g["outcome"] else ""
        print(f"generation {g['generation']}: population {g['population']}, births {g['births']}, "
              f"deaths {g['deaths']}, best fitness {g['fitness_max']:.4f}{end}")
    for w in window_ends:
        print(f"window of generation {w['generation']}: {w['robots']} robots")


if __name__ == "__main__":
    main()
