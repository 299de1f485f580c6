#!/usr/bin/env bash
# The loop's latency with its services composed in one process (mao-services:
# sensor bridge, controller, actuator and homology, each its own participant;
# Cyclone's local delivery) against the same loop as separate processes and
# against ddsperf's two hops (ping / pong), in one run, at 100 Hz and 1 kHz.
# The figure is the actuator's own: EPL source time -> command applied (its
# log at stop), no mao-monitor (whose readers would add remote deliveries).
# Needs the Release build (deploy/setup.sh build).
#   deploy/bench-composed.sh [SECONDS per loop and rate, default 30] [DOMAIN, default 223]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="$root/build/bin"
seconds="${1:-30}"
domain="${2:-223}"
out="$root/out/bench-composed"
mkdir -p "$out"
export CYCLONEDDS_URI="file://$root/deploy/cyclonedds-loopback.xml"
source "$root/deploy/loop-services.sh"
cleanup() { mao_loop_stop; }
trap cleanup EXIT

echo "$(date -u +%FT%TZ); machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs); load $(cut -d' ' -f1-3 /proc/loadavg)"
for rate in 100 1000; do
  interval=$(awk "BEGIN{print 1/$rate}")
  common=(--domain "$domain" --profile nobeyama45m-paper --sample-interval "$interval" --enable --heartbeat 1)
  echo
  echo "== ${rate} Hz, ${seconds} s each"
  timeout $((seconds / 3 + 10)) ddsperf -D $((seconds / 3 + 3)) -i "$domain" pong > "$out/pong-$rate.log" 2>&1 &
  pids+=($!)
  sleep 0.5
  timeout $((seconds / 3 + 10)) ddsperf -D $((seconds / 3)) -i "$domain" ping "${rate}Hz" > "$out/ping-$rate.log" 2>&1 || true
  cleanup
  grep " mean " "$out/ping-$rate.log" | sed -E 's/.* 50% ([0-9.]+)us.*/\1/' | sort -g |
    awk '{v[NR]=$1} END {if (NR) printf "  ddsperf two hops p50 (median of %d per-second p50s): %.1f us\n", NR, v[int((NR+1)/2)]}'

  mao_loop_start "$out" "-separate-$rate" "${common[@]}"
  sleep "$((seconds + 3))"
  cleanup
  echo "  separate processes: $(grep -h "latency EPL sample -> command applied" "$out/actuator-separate-$rate.log" | sed 's/^.*\] //')"

  "$bin/mao-services" --run homology,actuator,controller,sensor-bridge "${common[@]}" > "$out/services-$rate.log" 2>&1 &
  pids+=($!)
  "$bin/mao-scenario-player" "${common[@]}" --scenario paper --loop > "$out/scenario-player-composed-$rate.log" 2>&1 &
  pids+=($!)
  sleep "$((seconds + 3))"
  cleanup
  echo "  composed (one process): $(grep -h "latency EPL sample -> command applied" "$out/services-$rate.log" | sed 's/^.*\] //')"
  grep -hE "latency EPL sample -> (received|command written)" "$out/services-$rate.log" | sed 's/^.*\] /    /'
done
