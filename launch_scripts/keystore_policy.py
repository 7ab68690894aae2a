#!/usr/bin/env python3
"""The SROS2 policy of the node set, and the keystore's governance.

`policy` prints the policy (sros2's format, policy.xsd 0.2.0) that grants
each node's enclave exactly the topics msgs/README.md gives it ("Topics":
who publishes, who subscribes), plus what every ROS 2 node has: `rosout`,
`parameter_events`, `ros_discovery_info` and the parameter services of its
own node names. `ros2 security generate_artifacts -p` turns it into the
enclaves and their signed permissions.

`finish KS` rewrites what sros2 writes for the domain of the shell it ran
in (ROS_DOMAIN_ID) to hold on every domain (0-232: the ecosystem and the
sweeps lease domains), and writes the governance (sros2's defaults, with
payloads protected by the submessage encryption of `metadata_protection_kind`
instead of `data_protection_kind`, which RustDDS only decrypts for payloads
whose length is a multiple of 4), each signed with the keystore's
permissions CA by sros2's own signing function.

usage: keystore_policy.py policy --controllers M [--slots N] [--without ENCLAVE:TOPIC]...
       keystore_policy.py finish KS
"""

import argparse
import pathlib
import re
import sys
import xml.etree.ElementTree as ET

PARAM_SERVICES = [
    "describe_parameters",
    "get_parameter_types",
    "get_parameters",
    "list_parameters",
    "set_parameters",
    "set_parameters_atomically",
]

# What a node always has: rosout, parameter events, the graph topic and
# /clock, which every node's spinner reads under use_sim_time ("physics ->
# all" in msgs/README.md).
COMMON_PUBLISH = ["/rosout", "/parameter_events", "/ros_discovery_info"]
COMMON_SUBSCRIBE = ["/ros_discovery_info", "/clock"]

EVO = "/evolution/"
MANAGER_ONLY = [EVO + t for t in ("roster", "window_start", "eval_request", "genomes", "matings", "generation", "config")]
ROBOT_KINDS = ["joint_states", "direction", "joint_commands"]


def robot(k, kind):
    return f"/robot_{k}/{kind}"


def enclaves(controllers, slots):
    """enclave -> (node names with parameter services, publish, subscribe)."""
    every_slot = range(slots)
    physics_pub = ["/clock", "/arena/poses", "/arena/markers", "/lockstep/states", EVO + "window_end", EVO + "eval_result"]
    physics_pub += [robot(k, kind) for k in every_slot for kind in ("joint_states", "direction")]
    # eval_result too: which requests are already answered (msgs/README.md,
    # "Who may publish what").
    physics_sub = ["/lockstep/commands", EVO + "roster", EVO + "window_start", EVO + "eval_request",
                   EVO + "eval_result", EVO + "generation"]
    physics_sub += [robot(k, "joint_commands") for k in every_slot]
    out = {
        "/spatial_ee/physics": (["physics"], physics_pub, physics_sub),
        "/spatial_ee/evolution_manager": (
            ["evolution_manager"],
            list(MANAGER_ONLY),
            [EVO + "controllers_ready", EVO + "window_end", EVO + "eval_result"],
        ),
    }
    for p in range(controllers):
        own = [k for k in every_slot if k % controllers == p]
        out[f"/spatial_ee/controller_{p}"] = (
            [f"controller_process_{p}"],
            ["/lockstep/commands", EVO + "controllers_ready"] + [robot(k, "joint_commands") for k in own],
            ["/lockstep/states", EVO + "roster", EVO + "generation"]
            + [robot(k, kind) for k in own for kind in ("joint_states", "direction")],
        )
    everything = ["/clock", "/arena/poses", "/arena/markers", "/lockstep/states", "/lockstep/commands"]
    everything += MANAGER_ONLY + [EVO + t for t in ("controllers_ready", "window_end", "eval_result")]
    everything += [robot(k, kind) for k in every_slot for kind in ROBOT_KINDS]
    out["/spatial_ee/bag_recorder"] = (["bag_recorder"], [], everything)
    out["/spatial_ee/foxglove_bridge"] = (
        ["foxglove_bridge"],
        [],
        ["/arena/poses", "/clock", EVO + "roster", EVO + "genomes", EVO + "generation"],
    )
    return out


def policy(args):
    drop = {}
    for item in args.without:
        enclave, sep, topic = item.partition(":")
        if not sep or not topic.startswith("/"):
            sys.exit(f"keystore_policy: --without {item}: expected ENCLAVE:/TOPIC")
        drop.setdefault(enclave, set()).add(topic)
    table = enclaves(args.controllers, args.slots)
    unknown = set(drop) - set(table)
    if unknown:
        sys.exit(f"keystore_policy: --without: no enclave {sorted(unknown)} (the enclaves: {', '.join(table)})")
    root = ET.Element("policy", version="0.2.0")
    encl = ET.SubElement(root, "enclaves")
    for path, (nodes, pub, sub) in table.items():
        gone = drop.get(path, set())
        for t in gone:
            if t not in pub and t not in sub:
                sys.exit(f"keystore_policy: --without {path}:{t}: that enclave has no such topic")
        e = ET.SubElement(encl, "enclave", path=path)
        profiles = ET.SubElement(e, "profiles")
        prof = ET.SubElement(profiles, "profile", ns="/", node=nodes[0])
        for mode, names in (("publish", COMMON_PUBLISH + pub), ("subscribe", COMMON_SUBSCRIBE + sub)):
            names = [n for n in names if n not in gone]
            if names:
                topics = ET.SubElement(prof, "topics", {mode: "ALLOW"})
                for n in names:
                    ET.SubElement(topics, "topic").text = n
        services = ET.SubElement(prof, "services", reply="ALLOW")
        for node in nodes:
            for s in PARAM_SERVICES:
                ET.SubElement(services, "service").text = f"/{node}/{s}"
    ET.indent(root)
    sys.stdout.write('<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n")


GOVERNANCE = """<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
    xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
        <id_range><min>0</min><max>232</max></id_range>
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>SIGN</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>NONE</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
"""

DOMAIN_ID = re.compile(r"<id>\s*\d+\s*</id>")
EVERY_DOMAIN = "<id_range><min>0</min><max>232</max></id_range>"


def finish(args):
    from sros2._utilities import create_smime_signed_file

    ks = pathlib.Path(args.keystore)
    ca_cert = ks / "public" / "permissions_ca.cert.pem"
    ca_key = ks / "private" / "permissions_ca.key.pem"
    for f in (ca_cert, ca_key):
        if not f.is_file():
            sys.exit(f"keystore_policy: {ks} is no SROS2 keystore: {f} is missing")
    gov = ks / "enclaves" / "governance.xml"
    gov.write_text(GOVERNANCE)
    create_smime_signed_file(ca_cert, ca_key, gov, ks / "enclaves" / "governance.p7s")
    n = 0
    for perm in sorted((ks / "enclaves").rglob("permissions.xml")):
        text = DOMAIN_ID.sub(EVERY_DOMAIN, perm.read_text())
        perm.write_text(text)
        create_smime_signed_file(ca_cert, ca_key, perm, perm.with_suffix(".p7s"))
        n += 1
    print(f"keystore: governance and {n} permissions signed for domains 0-232", file=sys.stderr)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("policy")
    p.add_argument("--controllers", type=int, required=True)
    p.add_argument("--slots", type=int, default=150)
    p.add_argument("--without", action="append", default=[])
    f = sub.add_parser("finish")
    f.add_argument("keystore")
    args = ap.parse_args()
    if args.cmd == "policy":
        if args.controllers < 1 or not 1 <= args.slots <= 150:
            sys.exit("keystore_policy: --controllers must be >= 1 and --slots in [1, 150]")
        policy(args)
    else:
        finish(args)


if __name__ == "__main__":
    main()
