#!/usr/bin/env bash
# One-command set-up of the ServoBot workspace, safe to run again at any time.
#   scripts/setup.sh              install what is missing, build what changed
#   scripts/setup.sh --reinstall  recreate .venv from scratch first
#   scripts/setup.sh --help       print this
# Without /opt/ros/jazzy it installs ROS 2 Jazzy from PyPI's ros-jazzy-* wheels
# (pinned in requirements.txt) into .venv and mends their known defects; with it,
# it uses the apt install and puts only the Python libraries into .venv.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

case "${1:-}" in
  '') ;;
  --reinstall) rm -rf .venv build install log ;;
  -h|--help) sed -n '2,8p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
  *) printf 'setup error: unknown option %s (see scripts/setup.sh --help)\n' "$1" >&2; exit 2 ;;
esac
# Ctrl-C: say so, rather than the error of the step it stopped (the state is consistent:
# every step checks what is there when run again).
trap 'printf "\nsetup: interrupted; run scripts/setup.sh again to finish\n" >&2; exit 130' INT

say() { printf 'setup: %s\n' "$*"; }
fail() { printf 'setup error: %s\n' "$*" >&2; exit 1; }

PYTHON="${PYTHON:-python3}"
command -v "$PYTHON" >/dev/null || fail "no $PYTHON on PATH; install Python 3.11"
if [ -f /opt/ros/jazzy/setup.bash ] && [ -z "${SERVOBOT_FORCE_WHEELS:-}" ]; then
  MODE=apt
  REQUIREMENTS=requirements-apt.txt
  VENV_ARGS=(--system-site-packages)
else
  MODE=wheels
  REQUIREMENTS=requirements.txt
  VENV_ARGS=()
  "$PYTHON" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))' ||
    fail "PyPI's ros-jazzy-* wheels are built for CPython 3.11; $PYTHON is $("$PYTHON" --version 2>&1). Set PYTHON=python3.11."
fi

# 1. The virtual environment and its packages, skipped when the pinned list is unchanged.
stamp=.venv/.servobot-requirements.sha256
want="$(sha256sum "$REQUIREMENTS" | cut -d' ' -f1)-$MODE"
if [ ! -x .venv/bin/python ] || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  say "creating .venv and installing $REQUIREMENTS ($MODE)"
  [ -x .venv/bin/python ] || "$PYTHON" -m venv "${VENV_ARGS[@]}" .venv
  _ROS_WHEELS_BOOTSTRAP_COMPLETE=1 .venv/bin/python -m pip install -q --upgrade pip
  _ROS_WHEELS_BOOTSTRAP_COMPLETE=1 .venv/bin/python -m pip install -q -r "$REQUIREMENTS" ||
    fail "pip could not install $REQUIREMENTS (see the messages above)"
  echo "$want" > "$stamp"
  rm -f install/.servobot-build.sha256
else
  say ".venv is up to date"
fi

# 2. Mend the wheels (idempotent), then refuse to go on if a defect is left.
if [ "$MODE" = wheels ]; then
  _ROS_WHEELS_BOOTSTRAP_COMPLETE=1 .venv/bin/python scripts/mend_wheels.py ||
    fail "the wheels could not be mended (see above)"
fi

# shellcheck disable=SC1091
. scripts/env.sh

# 3. Build with colcon when any package source (or params/, which it installs) changed.
build_stamp=install/.servobot-build.sha256
src_hash="$( (find src params -type f ! -name '*.pyc' ! -path '*/__pycache__/*' ! -path '*/.pytest_cache/*' -print0 |
  sort -z | xargs -0 sha256sum) | sha256sum | cut -d' ' -f1)"
if [ "$(cat "$build_stamp" 2>/dev/null)" != "$src_hash" ]; then
  say "building the workspace with colcon"
  mkdir -p log
  if ! colcon build --event-handlers console_direct- \
      --cmake-args -DPython3_EXECUTABLE="$VIRTUAL_ENV/bin/python" -DBUILD_TESTING=OFF \
      > log/setup-build.txt 2>&1; then
    tail -n 30 log/setup-build.txt >&2 || true
    if grep -q '/opt/python/cp311' log/setup-build.txt 2>/dev/null; then
      fail "the build failed on the wheels' builder paths (/opt/python/cp311-cp311): run scripts/mend_wheels.py"
    fi
    fail "colcon build failed; the full log is log/setup-build.txt"
  fi
  echo "$src_hash" > "$build_stamp"
  rm -f install/.servobot-kernel-compiled
else
  say "install/ is up to date"
fi

# 4. Compile the simulator kernel into numba's cache once per build, so that the first
# run's workers load it (about a second) instead of compiling it (tens of seconds each).
if [ ! -f install/.servobot-kernel-compiled ]; then
  say "compiling the simulator kernel (numba; about a minute, once per build)"
  # shellcheck disable=SC1091
  . scripts/env.sh  # again: on a fresh clone install/ was not there the first time
  python -c 'from servobot_sim.bench_sim import compile_kernel; compile_kernel()' ||
    fail "the simulator kernel did not compile (see above)"
  touch install/.servobot-kernel-compiled
fi
if [ "$MODE" = apt ]; then
  say "ready (apt): . scripts/env.sh, then run nodes from install/ or with ros2 run"
else
  say "ready (wheels): . scripts/env.sh, then run nodes from install/<package>/lib/<package>/ (no ros2 command with the wheels)"
fi
