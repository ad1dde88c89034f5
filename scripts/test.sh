#!/usr/bin/env bash
# Every test of the workspace (set-up included):
#   scripts/test.sh            unit tests and linters of each package, then the
#                              multi-process tests in test/
#   scripts/test.sh -k resume  extra arguments go to each pytest run
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/setup.sh" || exit 1
# shellcheck disable=SC1091
. "$ROOT/scripts/env.sh"
status=0
declare -a summary
run() {  # run DIR LABEL ARGS...: pytest from DIR, as colcon test runs a package's tests
  local dir=$1 label=$2; shift 2
  echo "== $label"
  (cd "$dir" && python -m pytest -q -p no:cacheprovider "$@")
  local rc=$?
  # exit code 5 = no test collected (a -k filter that matched nothing here)
  if [ $rc -ne 0 ] && [ $rc -ne 5 ]; then status=1; summary+=("$label: FAILED ($rc)"); else summary+=("$label: ok"); fi
}
for pkg in servobot_sim servobot_ga servobot_bridge; do
  run "$ROOT/src/$pkg" "$pkg" test "$@"
done
run "$ROOT" "integration (test/)" test "$@"
echo "== summary"
printf '%s\n' "${summary[@]}"
exit $status
