#!/usr/bin/env bash
# End-to-end latency of the distributed loop, EPL sample publication to the
# actuator applying the command (two DDS hops and the controller), at 100 Hz
# and 1 kHz, with Cyclone's own round trip (ddsperf ping/pong, two hops) on
# the same loopback configuration as the floor. Also deadline misses and the
# CPU and memory of each service. Needs the Release build (deploy/setup.sh build).
#   deploy/bench-latency.sh [SECONDS per rate, default 60] [RT PRIORITY, default 0]
# MAO_BENCH_MONITOR=0 leaves mao-monitor out (the loop's writers then send to
# the loop's own readers only); the actuator's own latency log is the figure.
# RT PRIORITY > 0 runs the services (--realtime-priority) and ddsperf
# (chrt -f) under SCHED_FIFO at that priority: needs root or CAP_SYS_NICE.
# MAO_BENCH_CPUS=LIST (e.g. 1) pins the loop's path - sensor bridge,
# controller, actuator (--cpus) - and, for a like floor, ddsperf ping and
# pong (taskset) to those CPUs; the player and the homology model stay free.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="$root/build/bin"
seconds="${1:-60}"
rt="${2:-0}"
chrt=()
if [ "$rt" -gt 0 ]; then chrt=(chrt -f "$rt"); fi
cpus="${MAO_BENCH_CPUS:-}"
pin=()
loop_pin=()
if [ -n "$cpus" ]; then pin=(taskset -c "$cpus"); loop_pin=(--cpus "$cpus"); fi
out="$root/out/bench"
mkdir -p "$out"
export CYCLONEDDS_URI="file://$root/deploy/cyclonedds-loopback.xml"
source "$root/deploy/loop-services.sh"
cleanup() { mao_loop_stop; }
trap cleanup EXIT

echo "scheduling: $([ "$rt" -gt 0 ] && echo "SCHED_FIFO priority $rt" || echo "normal (SCHED_OTHER)")$([ -n "$cpus" ] && echo ", loop path and ddsperf on CPUs $cpus")"
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(free -g | awk '/Mem/{print $2}') GiB"
for rate in 100 1000; do
  interval=$(awk "BEGIN{print 1/$rate}")
  domain=$((rate == 100 ? 31 : 32))
  echo
  echo "== ${rate} Hz, ${seconds} s"
  # Floor: ddsperf ping at the loop's rate against a pong, same configuration.
  timeout $((seconds / 4 + 10)) "${chrt[@]}" "${pin[@]}" ddsperf -D $((seconds / 4 + 3)) -i "$domain" pong > "$out/pong-$rate.log" 2>&1 &
  pids+=($!)
  sleep 0.5
  timeout $((seconds / 4 + 10)) "${chrt[@]}" "${pin[@]}" ddsperf -D $((seconds / 4)) -i "$domain" ping "${rate}Hz" > "$out/ping-$rate.log" 2>&1 || true
  cleanup
  echo "ddsperf round trip (two hops), each second (the floor is their median p50):"
  grep " mean " "$out/ping-$rate.log" | sed 's/^/  /'
  grep " mean " "$out/ping-$rate.log" | sed -E 's/.* 50% ([0-9.]+)us.*/\1/' | sort -g |
    awk '{v[NR]=$1} END {if (NR) printf "  ddsperf two-hop p50 (median over %d s): %.1f us\n", NR, v[int((NR+1)/2)]}'
  # The platform's own jitter at this period, same CPUs and scheduling (it
  # says so itself when cyclictest is missing; late wake-ups exit 1).
  "$root/deploy/platform-jitter.sh" "$rate" "$seconds" "$cpus" "$rt" || true
  common=(--domain "$domain" --profile nobeyama45m-paper --sample-interval "$interval" --enable --heartbeat 1
          --realtime-priority "$rt")
  mao_loop_start "$out" "-$rate" "${common[@]}" -- "${loop_pin[@]}"
  sleep 3
  start_ticks=$(awk '{print $14+$15}' /proc/"${pids[2]}"/stat)
  if [ "${MAO_BENCH_MONITOR:-1}" != 0 ]; then
    "$bin/mao-monitor" --domain "$domain" --interval "$seconds" --duration "$((seconds + 1))" > "$out/monitor-$rate.log" 2>&1 || true
    echo "loop latency and rates (mao-monitor, the report over the whole run):"
    awk '/^--- interval/ {n++} n == 1' "$out/monitor-$rate.log" |
      grep -iE "latency|mao_epl |mao_command |mao_state " | sed 's/^/  /'
  else
    echo "(no mao-monitor: the loop's writers send to the loop's readers only)"
    sleep "$((seconds + 1))"
  fi
  echo "per service: CPU (average since start, % of one core), RSS:"
  for pid in "${pids[@]}"; do
    ps -o comm=,%cpu=,rss= -p "$pid" | awk '{printf "  %-22s %5s %%  %6.1f MiB\n", $1, $2, $3/1024}'
  done
  "$bin/maoctl" status --domain "$domain" --wait 1 | sed 's/^/  /' || true
  cleanup
  echo "the actuator's own figure (EPL source time -> command applied, every command since start):"
  grep "latency EPL sample" "$out/actuator-$rate.log" | sed 's/^.*\] /  /'
  echo "the controller's (EPL source time -> sample received, -> command written):"
  grep "latency EPL sample" "$out/controller-$rate.log" | sed 's/^.*\] /  /'
done
