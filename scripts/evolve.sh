#!/usr/bin/env bash
# The main job: evolve a ServoBot with params/evolve.yaml (set-up included).
#   scripts/evolve.sh [--ros-args -p generations:=50 -p run_name:=quick ...]
set -euo pipefail
if [ "${1:-}" = --help ] || [ "${1:-}" = -h ]; then
  sed -n '2,3p' "$0" | sed 's/^# \{0,1\}//'
  echo "Parameters: params/evolve.yaml; each one's default, range and description: install/servobot_ga/lib/servobot_ga/coordinator --help (after . scripts/env.sh)."
  echo "A second run needs another run_name (or resume:=true): a run folder is never overwritten."
  exit 0
fi
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/setup.sh" >&2
# shellcheck disable=SC1091
. "$ROOT/scripts/env.sh"
cd "$ROOT"
# Workers are found on this host only, unless the caller set a discovery range
# (ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET for a lab's workers).
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
if [ "${1:-}" = --ros-args ]; then shift; fi
exec "$ROOT/install/servobot_ga/lib/servobot_ga/coordinator" \
  --ros-args --params-file "$ROOT/params/evolve.yaml" "$@"
