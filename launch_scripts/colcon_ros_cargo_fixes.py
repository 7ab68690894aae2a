"""Two fixes to colcon-ros-cargo 0.2.0 (launch_scripts/requirements-ros.txt),
applied to the installed copy in .venv by setup.sh; idempotent.

1. Its build task writes `[patch.crates-io]`, the Rust packages it found in
   the install spaces, into ./.cargo/config.toml, replacing that file. Here
   the table is always empty (nodes/spatial_ee asks for no index entry), and
   the repository's own .cargo/config.toml (MuJoCo's link folder) must
   survive `colcon build` at the root: nothing is written when there is
   nothing to patch.
2. colcon-cargo's build task reads `cargo metadata` through colcon's line
   reader, whose lines end at 64 KiB; this workspace's metadata is one
   longer line, so the task failed parsing nothing. An ament_cargo build
   uses the metadata only to decide on a `cargo install` step it never
   runs (cargo ament-build installs), so it does not ask for it.
"""

import sys

import colcon_ros_cargo.task.ament_cargo.build as build

# (text the fix goes next to, the fix, whether it goes before that text)
FIXES = [
    (
        '    :param package_paths: A mapping of package names to paths\n    """\n',
        '    if not package_paths:\n        return\n',
        False,
    ),
    (
        '    # Installation is done by cargo ament-build\n',
        '    async def _get_metadata(self, env):  # noqa: D102\n'
        '        return {}\n\n',
        True,
    ),
]


def main():
    path = build.__file__
    src = open(path).read()
    fixed = src
    for anchor, addition, before in FIXES:
        done = addition + anchor if before else anchor + addition
        if done in fixed:
            continue
        if anchor not in fixed:
            sys.exit(f'colcon_ros_cargo_fixes: {path} changed; cannot apply the fix at {anchor!r}')
        fixed = fixed.replace(anchor, done, 1)
    if fixed != src:
        open(path, 'w').write(fixed)


if __name__ == '__main__':
    main()
