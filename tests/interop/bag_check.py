#!/usr/bin/env python3
"""Read a rosbag2 bag with two independent readers and check it.

1. PyPI `rosbags` opens the bag folder (metadata.yaml + MCAP storage). Its
   topics, types and message counts must match metadata.yaml, and every
   message must deserialize with the message definitions stored in the bag
   (a typestore built from the bag's ros2msg schemas alone). The stored
   definitions of standard types must have the same fields as rosbags' own
   ROS 2 Jazzy definitions, and every topic's type_description_hash must be
   the RIHS01 hash rosbags computes (and Jazzy's, for standard types).
2. Foxglove's `mcap` reader reads the MCAP summary (profile ros2, ros2msg
   schemas, cdr channels, statistics) and its ROS 2 decoder decodes every
   message from the schema text.

Prints one JSON object: {"messages": n, "chunk_compression": [...], "topics": {name: {"type": t,
"count": n, "qos": [...], "first_ns": t0, "last_ns": t1}}, "first": {...}, "last": {...}} where
first_ns/last_ns are a topic's first and last log times (absent for a topic without messages)
and first/last hold, per topic, the first and last message as plain values. Exit status 0
when every check passed, 1 otherwise (the reason on stderr).

    usage: bag_check.py BAG_DIR
"""

import json
import sys
from pathlib import Path

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from ruamel.yaml import YAML

# Same folder: the Jazzy-message-to-plain-values helper of the CDR checker.
from rosbags_check import plain


def fail(msg):
    print(f"bag_check: {msg}", file=sys.stderr)
    sys.exit(1)


def check_rosbags(bag, meta):
    jazzy = get_typestore(Stores.ROS2_JAZZY)
    from_bag = get_typestore(Stores.EMPTY)
    counts = {t["topic_metadata"]["name"]: t for t in meta["topics_with_message_count"]}
    out = {}
    with Reader(bag) as reader:
        if reader.message_count != meta["message_count"]:
            fail(f"rosbags counts {reader.message_count} messages, metadata.yaml {meta['message_count']}")
        for c in reader.connections:
            want = counts.get(c.topic)
            if want is None:
                fail(f"rosbags sees topic {c.topic} that metadata.yaml does not list")
            if c.msgtype != want["topic_metadata"]["type"] or c.msgcount != want["message_count"]:
                fail(f"{c.topic}: rosbags {c.msgtype} x{c.msgcount}, metadata {want['topic_metadata']['type']} x{want['message_count']}")
            if c.msgdef.data == "":
                fail(f"{c.topic}: no message definition stored")
            types = get_types_from_msg(c.msgdef.data, c.msgtype)
            from_bag.register(types)
            stored_hash = want["topic_metadata"].get("type_description_hash", "")
            if stored_hash != from_bag.hash_rihs01(c.msgtype):
                fail(f"{c.topic}: type_description_hash {stored_hash!r} is not the RIHS01 hash of the stored definition")
            if c.msgtype in jazzy.fielddefs and stored_hash != jazzy.hash_rihs01(c.msgtype):
                fail(f"{c.topic}: type_description_hash differs from ROS 2 Jazzy's")
            for name in types:
                if name in jazzy.fielddefs and not name.startswith("spatial_ee_msgs/"):
                    if from_bag.fielddefs[name] != jazzy.fielddefs[name]:
                        fail(f"stored definition of {name} differs from ROS 2 Jazzy's")
            out[c.topic] = {"type": c.msgtype, "count": c.msgcount,
                            "qos": [q.reliability.name.lower() + "/" + q.durability.name.lower() + "/" + str(q.depth)
                                    for q in c.ext.offered_qos_profiles]}
        if set(out) != set(counts):
            fail(f"metadata.yaml lists topics rosbags does not see: {sorted(set(counts) - set(out))}")
        first, last, n = {}, {}, 0
        for conn, t, raw in reader.messages():
            span = out[conn.topic]
            span.setdefault("first_ns", t)
            span["last_ns"] = t
            msg = from_bag.deserialize_cdr(raw, conn.msgtype)
            again = bytes(from_bag.serialize_cdr(msg, conn.msgtype))
            if again != bytes(raw):
                fail(f"{conn.topic}: a message re-encodes to other bytes")
            value = plain(msg, from_bag)
            first.setdefault(conn.topic, value)
            last[conn.topic] = value
            n += 1
    return out, first, last, n


def check_mcap(bag, meta):
    total = 0
    compression = set()
    for rel in meta["relative_file_paths"]:
        with open(Path(bag) / rel, "rb") as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            header = reader.get_header()
            if header.profile != "ros2":
                fail(f"{rel}: MCAP profile {header.profile!r}, not ros2")
            summary = reader.get_summary()
            if summary is None or summary.statistics is None:
                fail(f"{rel}: no MCAP summary statistics")
            for s in summary.schemas.values():
                if s.encoding != "ros2msg":
                    fail(f"{rel}: schema {s.name} encoded {s.encoding!r}")
            for ch in summary.channels.values():
                if ch.message_encoding != "cdr":
                    fail(f"{rel}: channel {ch.topic} encoded {ch.message_encoding!r}")
                if "offered_qos_profiles" not in ch.metadata:
                    fail(f"{rel}: channel {ch.topic} has no offered_qos_profiles")
            compression.update(c.compression for c in summary.chunk_indexes)
            decoded = sum(1 for _ in reader.iter_decoded_messages())
            if decoded != summary.statistics.message_count:
                fail(f"{rel}: decoded {decoded} of {summary.statistics.message_count} messages")
            total += decoded
    if total != meta["message_count"]:
        fail(f"mcap reads {total} messages, metadata.yaml says {meta['message_count']}")
    return sorted(compression)


def main(argv):
    if len(argv) != 1:
        print(__doc__, file=sys.stderr)
        return 2
    bag = argv[0]
    meta = YAML(typ="safe").load(Path(bag, "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    topics, first, last, n = check_rosbags(bag, meta)
    compression = check_mcap(bag, meta)
    print(json.dumps({"messages": n, "chunk_compression": compression, "topics": topics,
                      "first": first, "last": last}))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
