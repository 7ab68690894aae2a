#!/usr/bin/env bash
# Install everything this project needs on a fresh machine. Idempotent: when
# all is in place it only checks, in well under a second.
#   usage: bash launch_scripts/setup.sh
# What it installs:
#   third_party/mujoco/lib/libmujoco.so.3.17.0 (+ libmujoco.so symlink), taken
#   from the PyPI wheel mujoco==3.17.0 (Debian's MuJoCo 2.2.2 is too old and
#   mujoco-rs' auto-download needs GitHub).
#   .venv/: a Python virtual environment with the independent test peers of
#   launch_scripts/requirements-test.txt (skipped with SETUP_SKIP_PYTHON=1).
#   With SETUP_SLURM=1 (the SLURM sweep test): Debian's slurmctld, slurmd,
#   slurm-client and munge, for the one-node cluster of launch_scripts/slurm.sh.
#   chromium: Debian's headless browser, for the test that opens the
#   analysis report page (also skipped with SETUP_SKIP_PYTHON=1).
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

install_mujoco
if [ "${SETUP_SLURM:-0}" = 1 ]; then
  install_slurm
fi
if [ "${SETUP_SKIP_PYTHON:-0}" != 1 ]; then
  install_python_peers
  install_chromium
fi
