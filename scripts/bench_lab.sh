#!/usr/bin/env bash
# Lab scale: a coordinator and 4 workers on 5 hosts (network namespaces, UDP only,
# discovery over the subnet, as test/test_multihost.py does), run once without and
# once with a delay of delay_ms on every host's link. Needs root and iproute2.
#   sudo scripts/bench_lab.sh [generations=100] [population=256] [delay_ms=20]
# The delay, by the first method this kernel has (the output says which):
# - netem: the hosts joined by a bridge, tc netem delay on every host's egress, so a
#   request and its answer are each delayed delay_ms (one way: delay_ms);
# - userspace_hub, where the kernel has no sch_netem: each host's link is a TAP
#   device of scripts/delay_hub.py, which forwards every frame to all the other
#   hosts delay_ms after it read it: each frame is delayed once, so the one-way
#   delay is delay_ms, as with netem. Both runs go through the hub (the plain one
#   with delay 0), so that the difference is the delay's, not the hub's.
# The last line is `plain_s=<n> delayed_s=<n> netem_overhead_pct=<n> method=<m>`: the
# runs' generation time (the sum of stats.csv's wall_time_s) and the method. The line
# before it gives the median of the per-generation overheads (the runs breed the same
# generations), which a few slow generations of either run do not move.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
. "$ROOT/scripts/env.sh"
cd "$ROOT"
GENERATIONS="${1:-100}"
POPULATION="${2:-256}"
DELAY_MS="${3:-20}"
TAG="sbl$(($$ % 10000))"
SUBNET=10.213.78
HOSTS=(c w1 w2 w3 w4)
OUT="$(mktemp -d /tmp/bench_lab.XXXXXX)"
export ROS_DOMAIN_ID=$((100 + $$ % 100)) ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET \
  FASTDDS_BUILTIN_TRANSPORTS=UDPv4
PIDS=()
HUB_PID=

stop_hub() {  # the TAPs, and with them the hosts' links, go when the hub exits
  if [ -n "$HUB_PID" ]; then
    kill -TERM "$HUB_PID" 2>/dev/null || true
    wait "$HUB_PID" 2>/dev/null || true
    HUB_PID=
  fi
}

cleanup() {
  for pid in "${PIDS[@]}"; do kill -INT "$pid" 2>/dev/null || true; done
  stop_hub
  wait 2>/dev/null || true
  for h in "${HOSTS[@]}" sw; do ip netns del "$TAG$h" 2>/dev/null || true; done
}
trap cleanup EXIT

configure_host() {  # configure_host NS I: NS's link (NSe) gets address I, up, multicast
  local ns="$1" i="$2"
  ip -n "$ns" addr add "$SUBNET.$i/24" dev "${ns}e"
  ip -n "$ns" link set "${ns}e" up
  ip -n "$ns" link set lo up
  ip -n "$ns" route add 224.0.0.0/4 dev "${ns}e"
}

ip netns add "${TAG}sw"
if ip netns exec "${TAG}sw" tc qdisc add dev lo root netem delay 1ms 2>/dev/null; then
  METHOD=netem
elif [ -c /dev/net/tun ]; then
  METHOD=userspace_hub
else
  echo "bench_lab: this kernel has no netem qdisc (sch_netem) and there is no" \
    "/dev/net/tun for scripts/delay_hub.py; run it where either works" >&2
  exit 2
fi
for h in "${HOSTS[@]}"; do ip netns add "$TAG$h"; done
if [ "$METHOD" = netem ]; then
  ip -n "${TAG}sw" link add br0 type bridge mcast_snooping 0
  ip -n "${TAG}sw" link set br0 up
  i=1
  for h in "${HOSTS[@]}"; do
    ns="$TAG$h"
    ip link add "${ns}e" type veth peer name "${ns}p"
    ip link set "${ns}e" netns "$ns"
    ip link set "${ns}p" netns "${TAG}sw"
    ip -n "${TAG}sw" link set "${ns}p" master br0
    ip -n "${TAG}sw" link set "${ns}p" up
    configure_host "$ns" "$i"
    i=$((i + 1))
  done
fi

set_delay() {  # set_delay NAME DELAY_MS: from now on every frame is delayed DELAY_MS
  local name="$1" delay="$2" h ns i ports=()
  if [ "$METHOD" = netem ]; then
    for h in "${HOSTS[@]}"; do
      ns="$TAG$h"
      tc -n "$ns" qdisc del dev "${ns}e" root 2>/dev/null || true
      if [ "$delay" != 0 ]; then
        tc -n "$ns" qdisc add dev "${ns}e" root netem delay "${delay}ms"
      fi
    done
    return
  fi
  stop_hub
  for h in "${HOSTS[@]}"; do ports+=("$TAG${h}e=$TAG$h"); done
  python "$ROOT/scripts/delay_hub.py" --delay-ms "$delay" "${ports[@]}" \
    >"$OUT/${name}_hub.log" 2>&1 &
  HUB_PID=$!
  # it says so once every TAP is in its namespace (10 s at most)
  for _ in $(seq 100); do
    if grep -q '^delay_hub: forwarding' "$OUT/${name}_hub.log" \
      || ! kill -0 "$HUB_PID" 2>/dev/null; then break; fi
    sleep 0.1
  done
  if ! grep -q '^delay_hub: forwarding' "$OUT/${name}_hub.log"; then
    echo "bench_lab: the delay hub did not start: $(cat "$OUT/${name}_hub.log")" >&2
    exit 2
  fi
  i=1
  for h in "${HOSTS[@]}"; do configure_host "$TAG$h" "$i"; i=$((i + 1)); done
}

run() {  # run NAME: print the generation time of one run
  local name="$1" h
  PIDS=()
  for h in w1 w2 w3 w4; do
    ip netns exec "$TAG$h" install/servobot_sim/lib/servobot_sim/worker \
      --ros-args -r "__node:=lab_$h" >"$OUT/${name}_$h.log" 2>&1 &
    PIDS+=($!)
  done
  ip netns exec "${TAG}c" install/servobot_ga/lib/servobot_ga/coordinator --ros-args \
    --params-file params/evolve.yaml -p output_dir:="$OUT" -p run_name:="$name" \
    -p local_workers:=0 -p min_workers:=4 -p generations:="$GENERATIONS" \
    -p population_size:="$POPULATION" -p validation_top:=0 >"$OUT/$name.log" 2>&1
  for pid in "${PIDS[@]}"; do kill -INT "$pid" 2>/dev/null || true; done
  wait "${PIDS[@]}" 2>/dev/null || true
  PIDS=()
  python - "$OUT/$name/stats.csv" <<'EOF'
import csv, sys
print(round(sum(float(r['wall_time_s']) for r in csv.DictReader(open(sys.argv[1]))), 2))
EOF
}

set_delay plain 0
plain=$(run plain)
echo "no delay ($METHOD): $GENERATIONS x $POPULATION in $plain s of generation time" >&2
set_delay delayed "$DELAY_MS"
delayed=$(run delayed)
echo "$METHOD ${DELAY_MS} ms each way: $delayed s" >&2
stop_hub
grep -h 'stack efficiency' "$OUT/plain.log" "$OUT/delayed.log" | sed 's/^.*\]: //' >&2
# Both runs breed the same generations (same seed), so generation g is the same work in
# each: the median of the per-generation overheads is not moved by a few slow ones.
python - "$OUT/plain/stats.csv" "$OUT/delayed/stats.csv" <<'EOF'
import csv, statistics, sys
plain, delayed = ([float(r['wall_time_s']) for r in csv.DictReader(open(path))]
                  for path in sys.argv[1:3])
extra = [100 * (d - p) / p for p, d in zip(plain, delayed)]
low, _, high = statistics.quantiles(extra, n=4) if len(extra) > 1 else extra * 3
print(f'per generation, delayed over plain: median {statistics.median(extra):.1f} %, '
      f'quartiles {low:.1f} to {high:.1f} %, of {len(extra)} generations; plain '
      f'{statistics.median(plain) * 1e3:.1f} ms a generation (median), delayed '
      f'{statistics.median(delayed) * 1e3:.1f} ms')
EOF
python - "$plain" "$delayed" "$METHOD" <<'EOF'
import sys
plain, delayed = map(float, sys.argv[1:3])
print(f'plain_s={plain:.2f} delayed_s={delayed:.2f} '
      f'netem_overhead_pct={100 * (delayed - plain) / plain:.1f} method={sys.argv[3]}')
EOF
