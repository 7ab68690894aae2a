#!/usr/bin/env bash
# Install everything this project needs on a fresh machine. Idempotent: when
# all is in place it only checks, in well under a second.
#   usage: bash launch_scripts/setup.sh
# What it installs:
#   third_party/mujoco/lib/libmujoco.so.3.17.0 (+ libmujoco.so symlink), taken
#   from the PyPI wheel mujoco==3.17.0 (Debian's MuJoCo 2.2.2 is too old and
#   mujoco-rs' auto-download needs GitHub).
#   .venv/: a Python virtual environment with the independent test peers of
#   launch_scripts/requirements-test.txt and the ROS 2 Jazzy client (rclpy on
#   Fast DDS) with the rosidl/colcon tool chain of requirements-ros.txt
#   (skipped with SETUP_SKIP_PYTHON=1).
#   target/colcon/install/spatial_ee_msgs: msgs/ built with `colcon build`
#   from those wheels (the workspace of colcon_defaults.yaml), rebuilt when
#   msgs/ changes.
#   The Jazzy `ros2` command line (with `ros2 launch` and `ros2 security`)
#   from the sources in vendor/ros2-python/, into .venv with the PyPI
#   packages of requirements-ros-cli.txt, unless a sourced Jazzy install
#   already provides `ros2` (also skipped with SETUP_SKIP_PYTHON=1).
#   SETUP_ROS_ONLY=1 installs just the venv, rclpy, `ros2` and the messages.
#   With SETUP_SLURM=1 (the SLURM sweep test): Debian's slurmctld, slurmd,
#   slurm-client and munge, for the one-node cluster of launch_scripts/slurm.sh.
#   chromium: Debian's headless browser, for the test that opens the
#   analysis report page (also skipped with SETUP_SKIP_PYTHON=1).
#   iptables and tcpdump: Debian's, for the lossy links of
#   launch_scripts/subnet.sh and the captures of its links (the tests of a
#   run over simulated hosts; also skipped with SETUP_SKIP_PYTHON=1).
#   libssl-dev, pkg-config: Debian's, for the build (RustDDS's DDS
#   Security plugins link OpenSSL).
#   ffmpeg, fonts-dejavu-core, libegl1, libgl1-mesa-dri: Debian's, for
#   `spatial-ee video` (MuJoCo renders offscreen through EGL, on the CPU
#   with Mesa's llvmpipe; ffmpeg encodes the MP4 and draws its overlay).
set -euo pipefail

MUJOCO_VERSION=3.17.0
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
libdir="$root/third_party/mujoco/lib"
lib="$libdir/libmujoco.so.$MUJOCO_VERSION"

log() { echo "setup: $*" >&2; }

install_mujoco() {
  if [ -f "$lib" ] && [ -L "$libdir/libmujoco.so" ] && [ "$(readlink "$libdir/libmujoco.so")" = "libmujoco.so.$MUJOCO_VERSION" ]; then
    return 0
  fi
  log "fetching MuJoCo $MUJOCO_VERSION from the PyPI wheel"
  local tmp
  tmp="$(mktemp -d)"
  trap 'rm -rf "$tmp"' RETURN
  python3 -m pip download --quiet --no-deps --only-binary=:all: \
    --python-version 3.11 --platform manylinux_2_28_x86_64 \
    "mujoco==$MUJOCO_VERSION" -d "$tmp"
  local wheel
  wheel="$(ls "$tmp"/mujoco-"$MUJOCO_VERSION"-*.whl | head -n 1)"
  python3 - "$wheel" "$tmp/lib" "$MUJOCO_VERSION" <<'PY'
import sys, zipfile, shutil, os
wheel, out, version = sys.argv[1:]
name = f"mujoco/libmujoco.so.{version}"
os.makedirs(out, exist_ok=True)
with zipfile.ZipFile(wheel) as z, z.open(name) as src, open(os.path.join(out, os.path.basename(name)), "wb") as dst:
    shutil.copyfileobj(src, dst)
PY
  mkdir -p "$libdir"
  mv "$tmp/lib/libmujoco.so.$MUJOCO_VERSION" "$lib.part"
  mv "$lib.part" "$lib"
  ln -sfn "libmujoco.so.$MUJOCO_VERSION" "$libdir/libmujoco.so"
  log "MuJoCo installed in $libdir"
}

install_python_peers() {
  local req="$root/launch_scripts/requirements-test.txt"
  local venv="$root/.venv"
  local stamp="$venv/.requirements.sha256"
  local want
  want="$(sha256sum "$req" | cut -d' ' -f1)"
  if [ -x "$venv/bin/python" ] && [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
    return 0
  fi
  log "installing the Python test peers into .venv"
  python3 -m venv "$venv"
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$req"
  echo "$want" > "$stamp"
}

install_slurm() {
  if command -v slurmctld >/dev/null && command -v slurmd >/dev/null && command -v sbatch >/dev/null && command -v munged >/dev/null; then
    return 0
  fi
  log "installing Debian's slurmctld slurmd slurm-client munge"
  local sudo=()
  [ "$(id -u)" -eq 0 ] || sudo=(sudo)
  "${sudo[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends \
    slurmctld slurmd slurm-client munge >/dev/null
}

# Headless Chromium (Debian's package) for the test that opens the
# analysis report page; like the Python peers, only for the tests.
install_chromium() {
  if command -v chromium >/dev/null 2>&1; then
    return 0
  fi
  log "installing Debian's chromium (headless report page test)"
  if [ "$(id -u)" = 0 ]; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends chromium >/dev/null
  else
    sudo apt-get update -qq
    sudo DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends chromium >/dev/null
  fi
}

# rclpy and the rosidl tool chain from PyPI, into the same .venv. Their
# cmake export files name the include folders of the Python the wheels were
# built with (/opt/python/cp311-cp311/...); they are rewritten to this
# venv's, or colcon builds of interface packages fail to find Python.h.
install_ros_peers() {
  local req="$root/launch_scripts/requirements-ros.txt"
  local fixes="$root/launch_scripts/colcon_ros_cargo_fixes.py"
  local venv="$root/.venv"
  local stamp="$venv/.requirements-ros.sha256"
  local want
  want="$(cat "$req" "$fixes" | sha256sum | cut -d' ' -f1)"
  if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
    return 0
  fi
  log "installing rclpy (ROS 2 Jazzy) and the rosidl/colcon tool chain into .venv"
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$req"
  "$venv/bin/python" - "$venv" <<'PY'
import glob, os, sys, sysconfig
import numpy
venv = sys.argv[1]
py_inc = sysconfig.get_paths()["include"]
np_inc = numpy.get_include()
for f in glob.glob(os.path.join(venv, "share", "*", "cmake", "*rosidl_generator_py*Export*.cmake")):
    text = open(f).read()
    new = text.replace("/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include", np_inc)
    new = new.replace("/opt/python/cp311-cp311/include/python3.11", py_inc)
    if new != text:
        open(f, "w").write(new)
PY
  "$venv/bin/python" "$fixes"
  echo "$want" > "$stamp"
}

# `colcon build` of msgs/ (spatial_ee_msgs) as on a Jazzy install, in the
# repository's colcon workspace (colcon_defaults.yaml: target/colcon/):
# rebuilt only when the package's files or the tool chain change. The
# workspace's other package, nodes/spatial_ee, is built by `colcon build`
# after cargo (launch_scripts/test.sh); its cargo build directory gets
# target/release as its release folder, so colcon's cargo reuses the
# project's release build instead of compiling everything a second time.
build_msgs() {
  local venv="$root/.venv"
  local ws="$root/target/colcon"
  local stamp="$ws/.msgs-inputs.sha256"
  local want
  want="$(cd "$root/msgs" && cat package.xml CMakeLists.txt msg/*.msg "$venv/.requirements-ros.sha256" | sha256sum | cut -d' ' -f1)"
  mkdir -p "$ws/build/spatial_ee" "$root/target/release"
  [ -e "$ws/build/spatial_ee/release" ] || ln -s ../../../release "$ws/build/spatial_ee/release"
  # The venv is an ament prefix (its share/ holds the Jazzy wheels'
  # packages) but no colcon install: colcon warns of an AMENT_PREFIX_PATH
  # entry without local_setup files, so it gets empty ones.
  local shell
  for shell in sh bash zsh; do
    [ -f "$venv/local_setup.$shell" ] || echo "# The venv as an ament prefix (launch_scripts/setup.sh): nothing to set up." > "$venv/local_setup.$shell"
  done
  if [ -f "$ws/install/spatial_ee_msgs/share/spatial_ee_msgs/package.xml" ] && [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
    return 0
  fi
  log "colcon build of msgs/ (spatial_ee_msgs) into target/colcon"
  # (target/colcon-msgs/: where earlier versions built it alone.)
  rm -rf "$ws/build/spatial_ee_msgs" "$ws/install/spatial_ee_msgs" "$root/target/colcon-msgs"
  (
    cd "$root"
    colcon_env
    colcon build --packages-select spatial_ee_msgs --cmake-args -DBUILD_TESTING=OFF -DPython3_EXECUTABLE="$venv/bin/python" >"$ws/colcon-msgs.log" 2>&1
  ) || { log "colcon build failed; see $ws/colcon-msgs.log"; tail -n 30 "$ws/colcon-msgs.log" >&2; return 1; }
  echo "$want" > "$stamp"
}

# The environment colcon builds in: the venv's tools and Jazzy packages.
colcon_env() {
  local venv="$root/.venv"
  export PATH="$venv/bin:$PATH" VIRTUAL_ENV="$venv"
  export AMENT_PREFIX_PATH="$venv" CMAKE_PREFIX_PATH="$venv" LD_LIBRARY_PATH="$venv/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
}

# The `ros2` command line of Jazzy, as its pure-Python sources (PyPI has
# only Jazzy's compiled part): each package installed without its declared
# dependencies (rclpy and the message packages are the wheels already in
# the venv), reinstalled when the sources or the pins change.
install_ros2_cli() {
  local venv="$root/.venv"
  local req="$root/launch_scripts/requirements-ros-cli.txt"
  local tools="$root/vendor/ros2-python/ros2-jazzy-python-tools.tar.gz"
  local stamp="$venv/.ros2-cli.sha256"
  local found
  found="$(command -v ros2 2>/dev/null || true)"
  if [ -n "$found" ] && [ -n "${ROS_DISTRO:-}" ] && [ "$found" != "$venv/bin/ros2" ]; then
    return 0
  fi
  local want
  want="$(cat "$req" "$tools" "$venv/.requirements-ros.sha256" | sha256sum | cut -d' ' -f1)"
  if [ -x "$venv/bin/ros2" ] && [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
    return 0
  fi
  log "installing the ROS 2 Jazzy command line (ros2, ros2 launch, ros2 security) into .venv"
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$req"
  local tmp
  tmp="$(mktemp -d)"
  trap 'rm -rf "$tmp"' RETURN
  tar xzf "$tools" -C "$tmp"
  local p
  for p in rosidl_runtime_py ros2cli ros2topic ros2node ros2param ros2service \
           ros2interface ros2pkg ros2run ros2action launch launch_xml launch_yaml \
           launch_ros ros2launch sros2; do
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
      --no-deps --no-build-isolation "$tmp/$p" >"$tmp/pip.log" 2>&1 \
      || { log "installing $p failed:"; tail -n 20 "$tmp/pip.log" >&2; return 1; }
  done
  echo "$want" > "$stamp"
}

# What `spatial-ee video` needs besides MuJoCo: ffmpeg (and ffprobe, which
# its test uses) with the overlay's font, and an EGL with a CPU renderer.
install_video() {
  local missing=()
  command -v ffmpeg >/dev/null 2>&1 && command -v ffprobe >/dev/null 2>&1 || missing+=(ffmpeg)
  local pkg
  for pkg in fonts-dejavu-core libegl1 libgl1-mesa-dri; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q 'install ok installed' || missing+=("$pkg")
  done
  [ "${#missing[@]}" -eq 0 ] && return 0
  log "installing Debian's ${missing[*]} (spatial-ee video)"
  local sudo=()
  [ "$(id -u)" -eq 0 ] || sudo=(sudo)
  "${sudo[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

# The lossy links of launch_scripts/subnet.sh drop packets with iptables.
install_net_tools() {
  command -v iptables >/dev/null 2>&1 && command -v tcpdump >/dev/null 2>&1 && return 0
  log "installing Debian's iptables and tcpdump (lossy links of launch_scripts/subnet.sh, captures of its links)"
  local sudo=()
  [ "$(id -u)" -eq 0 ] || sudo=(sudo)
  "${sudo[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends iptables tcpdump >/dev/null
}

# The build's C dependencies: OpenSSL (headers and pkg-config) for the DDS
# Security plugins of RustDDS.
install_build_deps() {
  pkg-config --exists openssl 2>/dev/null && return 0
  log "installing Debian's libssl-dev and pkg-config (DDS Security)"
  local sudo=()
  [ "$(id -u)" -eq 0 ] || sudo=(sudo)
  "${sudo[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends libssl-dev pkg-config >/dev/null
}

# SETUP_ROS_ONLY=1 (launch_scripts/ros2_env.sh): only the venv, rclpy, the
# `ros2` command line and the messages.
if [ "${SETUP_ROS_ONLY:-0}" = 1 ]; then
  install_python_peers
  install_ros_peers
  install_ros2_cli
  build_msgs
  exit 0
fi
install_mujoco
install_build_deps
install_video
if [ "${SETUP_SLURM:-0}" = 1 ]; then
  install_slurm
fi
if [ "${SETUP_SKIP_PYTHON:-0}" != 1 ]; then
  install_python_peers
  install_chromium
  install_net_tools
  install_ros_peers
  install_ros2_cli
  build_msgs
fi
