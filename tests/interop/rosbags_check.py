#!/usr/bin/env python3
"""Decode serialized ROS 2 messages with an independent implementation.

PyPI `rosbags` ships the message definitions of every ROS 2 distribution
and its own CDR codec. For each (TYPE, FILE) pair given, this reads FILE
(one message as it goes on the wire: the 4-byte encapsulation header
00 01 00 00 for CDR little-endian, then the body), decodes it with the Jazzy
typestore, encodes the result again and prints one JSON object per pair on a
line of its own:

    {"type": TYPE, "reencoded_equal": bool, "length": n, "reencoded_length": m,
     "fields": [names in definition order], "constants": {NAME: value},
     "msg": {...fields...}}

`msg` holds every field by its ROS name (nested messages as objects,
sequences as lists, uint8 arrays as lists of ints); `fields` and `constants`
are those of TYPE's Jazzy definition. Exit status 0 when every
file decoded, 1 otherwise (the error goes to stderr).

    usage: rosbags_check.py TYPE FILE [TYPE FILE ...]
    e.g.   rosbags_check.py visualization_msgs/msg/MarkerArray /tmp/markers.cdr
"""

import json
import sys

import numpy as np
from rosbags.typesys import Stores, get_typestore


def plain(value, typestore):
    """A rosbags message as JSON-ready Python values: only the fields of
    the Jazzy definition (not its constants), in definition order."""
    msgtype = getattr(value, "__msgtype__", None)
    if msgtype is not None:
        _, fields = typestore.fielddefs[msgtype]
        return {name: plain(getattr(value, name), typestore) for name, _ in fields}
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [plain(v, typestore) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (bytes, bytearray)):
        return list(value)
    return value


def main(argv):
    if len(argv) < 2 or len(argv) % 2:
        print(__doc__, file=sys.stderr)
        return 2
    typestore = get_typestore(Stores.ROS2_JAZZY)
    for typename, path in zip(argv[0::2], argv[1::2]):
        with open(path, "rb") as f:
            raw = f.read()
        try:
            msg = typestore.deserialize_cdr(raw, typename)
            again = bytes(typestore.serialize_cdr(msg, typename))
        except Exception as e:  # noqa: BLE001 - report any decoder failure
            print(f"rosbags_check: {typename} from {path}: {type(e).__name__}: {e}", file=sys.stderr)
            return 1
        out = {
            "type": typename,
            "reencoded_equal": again == raw,
            "length": len(raw),
            "reencoded_length": len(again),
            "fields": [name for name, _ in typestore.fielddefs[typename][1]],
            "constants": {name: v for name, _, v in typestore.fielddefs[typename][0]},
            "msg": plain(msg, typestore),
        }
        print(json.dumps(out), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
