"""A Foxglove WebSocket client (foxglove.sdk.v1, the SDK's name for the
Foxglove WebSocket protocol; foxglove.websocket.v1 also offered) for the
live-view test: connects to the bridge, subscribes to every channel it
advertises, decodes each message (Foxglove's own schemas with Foxglove's
generated protobuf classes from PyPI `foxglove-schemas-protobuf`, the
others from the FileDescriptorSet the server advertises) until the server
closes the connection or the time is up, and writes a JSON summary.

usage: foxglove_client.py URL SECONDS OUT.json [count]
With `count` (the bench's viewer) messages are only counted, not decoded:
what the bridge costs is measured, not this client's protobuf decoding.
"""

import base64
import json
import struct
import sys
import time

from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from google.protobuf.json_format import MessageToDict
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect

import foxglove_schemas_protobuf.FrameTransforms_pb2 as ft
import foxglove_schemas_protobuf.PosesInFrame_pb2 as pif
import foxglove_schemas_protobuf.SceneUpdate_pb2 as su

OFFICIAL = {
    "foxglove.SceneUpdate": su.SceneUpdate,
    "foxglove.PosesInFrame": pif.PosesInFrame,
    "foxglove.FrameTransforms": ft.FrameTransforms,
}


def advertised_class(channel):
    """A message class from the channel's own FileDescriptorSet."""
    fds = descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(channel["schema"]))
    pool = descriptor_pool.DescriptorPool()
    for f in fds.file:
        pool.Add(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(channel["schemaName"]))


def main():
    url, seconds, out = sys.argv[1], float(sys.argv[2]), sys.argv[3]
    count_only = sys.argv[4:] == ["count"]
    channels = {}
    subs = {}
    classes = {}
    result = {"server_info": None, "channels": [], "counts": {}, "poses": [],
              "generation": [], "clock": 0, "last_scene": None, "tf_last": None,
              "decode_errors": []}
    next_sub = 1
    deadline = time.monotonic() + seconds
    for attempt in range(100):
        try:
            ws = connect(url, subprotocols=["foxglove.sdk.v1", "foxglove.websocket.v1"], open_timeout=5)
            break
        except OSError:
            time.sleep(0.1)
    else:
        raise SystemExit(f"cannot connect to {url}")
    with ws:
        while time.monotonic() < deadline:
            try:
                msg = ws.recv(timeout=max(0.05, deadline - time.monotonic()))
            except TimeoutError:
                break
            except ConnectionClosed:
                break
            if isinstance(msg, str):
                m = json.loads(msg)
                op = m.get("op")
                if op == "serverInfo":
                    result["server_info"] = m
                elif op == "advertise":
                    new = []
                    for c in m["channels"]:
                        channels[c["id"]] = c
                        result["channels"].append({k: c.get(k) for k in ("id", "topic", "encoding", "schemaName", "schemaEncoding", "metadata")})
                        classes[c["id"]] = OFFICIAL.get(c["schemaName"]) or advertised_class(c)
                        subs[next_sub] = c["id"]
                        new.append({"id": next_sub, "channelId": c["id"]})
                        next_sub += 1
                    ws.send(json.dumps({"op": "subscribe", "subscriptions": new}))
                continue
            if not msg or msg[0] != 1:
                continue
            sub_id, log_time = struct.unpack_from("<IQ", msg, 1)
            payload = msg[13:]
            cid = subs.get(sub_id)
            if cid is None:
                continue
            topic = channels[cid]["topic"]
            result["counts"][topic] = result["counts"].get(topic, 0) + 1
            if count_only:
                continue
            try:
                decoded = classes[cid].FromString(payload)
            except Exception as e:  # noqa: BLE001 - reported to the test
                result["decode_errors"].append(f"{topic}: {e}")
                continue
            if topic == "/arena/poses":
                result["poses"].append({
                    "log_time": log_time,
                    "stamp_ns": decoded.timestamp.seconds * 1_000_000_000 + decoded.timestamp.nanos,
                    "frame_id": decoded.frame_id,
                    "xy": [[p.position.x, p.position.y] for p in decoded.poses],
                })
            elif topic == "/evolution/generation":
                result["generation"].append(MessageToDict(decoded, preserving_proto_field_name=True, always_print_fields_with_no_presence=True))
            elif topic == "/clock":
                result["clock"] += 1
            elif topic == "/arena/scene":
                result["last_scene"] = {
                    "entities": [
                        {"id": e.id, "frame_id": e.frame_id, "cubes": len(e.cubes),
                         "cylinders": len(e.cylinders), "lines": len(e.lines),
                         "texts": [t.text for t in e.texts]}
                        for e in decoded.entities
                    ],
                }
            elif topic == "/tf":
                result["tf_last"] = [t.child_frame_id for t in decoded.transforms]
    with open(out, "w") as f:
        json.dump(result, f)


if __name__ == "__main__":
    main()
