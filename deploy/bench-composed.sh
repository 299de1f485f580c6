#!/usr/bin/env bash
# The loop's latency with its services composed in one process (mao-services:
# sensor bridge, controller, actuator and homology, each its own participant;
# Cyclone's local delivery) against the same loop as separate processes and
# against ddsperf's two hops (ping / pong), in one run, at 100 Hz and 1 kHz.
# The figure is the actuator's own: EPL source time -> command applied (its
# log at stop), no mao-monitor (whose readers would add remote deliveries).
# Needs the Release build (deploy/setup.sh build).
#   deploy/bench-composed.sh [SECONDS per loop and rate, default 30] [DOMAIN, default 223]
# MAO_BENCH_CPUS=LIST (e.g. 1) pins the loop's path - sensor bridge,
# controller, actuator (--cpus; composed: each one's thread) - and ddsperf
# ping and pong (taskset) to those CPUs, as deploy/bench-latency.sh does;
# the homology model and the scenario player stay free. Exit 2: bad argument.
set -euo pipefail
usage="usage: deploy/bench-composed.sh [SECONDS >= 6, default 30] [DOMAIN 0..230, default 223]"
[ $# -le 2 ] || { echo "bench-composed.sh: too many arguments ($*); $usage" >&2; exit 2; }
seconds="${1:-30}"
[[ "$seconds" =~ ^[0-9]+$ ]] && [ "$seconds" -ge 6 ] || { echo "bench-composed.sh: SECONDS = '$seconds': a whole number >= 6; $usage" >&2; exit 2; }
domain="${2:-223}"
[[ "$domain" =~ ^[0-9]+$ ]] && [ "$domain" -le 230 ] || { echo "bench-composed.sh: DOMAIN = '$domain': a DDS domain id 0..230; $usage" >&2; exit 2; }
cpus="${MAO_BENCH_CPUS:-}"
pin=() loop_pin=() composed_pin=()
if [ -n "$cpus" ]; then
  [[ "$cpus" =~ ^[0-9,-]+$ ]] || { echo "bench-composed.sh: MAO_BENCH_CPUS = '$cpus': a CPU list such as 1 or 0,1" >&2; exit 2; }
  pin=(taskset -c "$cpus")
  loop_pin=(-- --cpus "$cpus")
  composed_pin=(--for sensor-bridge --cpus "$cpus" --for controller --cpus "$cpus" --for actuator --cpus "$cpus")
fi
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="$root/build/bin"
out="$root/out/bench-composed"
mkdir -p "$out"
export CYCLONEDDS_URI="file://$root/deploy/cyclonedds-loopback.xml"
source "$root/deploy/loop-services.sh"
cleanup() { mao_loop_stop; }
trap cleanup EXIT

echo "$(date -u +%FT%TZ); machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs); load $(cut -d' ' -f1-3 /proc/loadavg)$([ -n "$cpus" ] && echo "; loop path and ddsperf on CPUs $cpus")"
for rate in 100 1000; do
  interval=$(awk "BEGIN{print 1/$rate}")
  common=(--domain "$domain" --profile nobeyama45m-paper --sample-interval "$interval" --enable --heartbeat 1)
  echo
  echo "== ${rate} Hz, ${seconds} s each"
  timeout $((seconds / 3 + 10)) "${pin[@]}" ddsperf -D $((seconds / 3 + 3)) -i "$domain" pong > "$out/pong-$rate.log" 2>&1 &
  pids+=($!)
  sleep 0.5
  timeout $((seconds / 3 + 10)) "${pin[@]}" ddsperf -D $((seconds / 3)) -i "$domain" ping "${rate}Hz" > "$out/ping-$rate.log" 2>&1 || true
  cleanup
  grep " mean " "$out/ping-$rate.log" | sed -E 's/.* 50% ([0-9.]+)us.*/\1/' | sort -g |
    awk '{v[NR]=$1} END {if (NR) printf "  ddsperf two hops p50 (median of %d per-second p50s): %.1f us\n", NR, v[int((NR+1)/2)]}'

  mao_loop_start "$out" "-separate-$rate" "${common[@]}" "${loop_pin[@]}"
  sleep "$((seconds + 3))"
  cleanup
  echo "  separate processes: $(grep -h "latency EPL sample -> command applied" "$out/actuator-separate-$rate.log" | sed 's/^.*\] //')"

  # The per-service arguments go last: after a --for, everything is that service's.
  "$bin/mao-services" --run homology,actuator,controller,sensor-bridge "${common[@]}" "${composed_pin[@]}" > "$out/services-$rate.log" 2>&1 &
  pids+=($!)
  "$bin/mao-scenario-player" "${common[@]}" --scenario paper --loop > "$out/scenario-player-composed-$rate.log" 2>&1 &
  pids+=($!)
  sleep "$((seconds + 3))"
  cleanup
  echo "  composed (one process): $(grep -h "latency EPL sample -> command applied" "$out/services-$rate.log" | sed 's/^.*\] //')"
  grep -hE "latency EPL sample -> (received|command written)" "$out/services-$rate.log" | sed 's/^.*\] /    /'
done
