#!/usr/bin/env bash
# Soak: the distributed loop at 1 kHz for a long run, with each process's
# resident memory sampled, to show that nothing grows with the length of the
# run (a night at 1 kHz is 4e7 samples). Runs the five services as
# deploy/bench-latency.sh does (deploy/loop-services.sh: paper profile at
# 1 ms, paper scenario looping, enabled) plus mao-monitor, on the loopback
# DDS configuration; samples VmRSS (/proc/PID/status) of each every EVERY
# seconds; prints per process the RSS at 1 min, the largest after it, at the
# end, and the growth (largest after 1 min minus at 1 min).
#   deploy/soak.sh [SECONDS, default 1800] [EVERY, default 10]
# Needs the Release build (deploy/setup.sh build). Exits 0 when no process
# grew by more than 1 MiB after the first minute, 1 when one did (or one
# died), 2 on bad arguments. The samples: out/soak/rss.csv; logs: out/soak/.
# Environment: MAO_SOAK_DOMAIN (DDS domain, default 36), MAO_OUT (out/soak),
# MAO_BIN (the binaries, default build/bin: e.g. another build to compare),
# MAO_DDS_CONFIG (a Cyclone XML file; default deploy/cyclonedds-loopback.xml).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
seconds="${1:-1800}"
every="${2:-10}"
usage="usage: deploy/soak.sh [SECONDS > 60, default 1800] [EVERY 1..60 s, default 10]"
if [ $# -gt 2 ]; then echo "soak.sh: too many arguments ($*); $usage" >&2; exit 2; fi
if ! [[ "$seconds" =~ ^[0-9]+$ ]] || [ "$seconds" -le 60 ]; then
  echo "soak.sh: SECONDS = '$seconds': must be a whole number of seconds > 60 (the growth is counted after the first minute); $usage" >&2
  exit 2
fi
if ! [[ "$every" =~ ^[0-9]+$ ]] || [ "$every" -lt 1 ] || [ "$every" -gt 60 ]; then
  echo "soak.sh: EVERY = '$every': must be a whole number of seconds in 1..60; $usage" >&2
  exit 2
fi
domain="${MAO_SOAK_DOMAIN:-36}"
if ! [[ "$domain" =~ ^[0-9]+$ ]] || [ "$domain" -gt 232 ]; then
  echo "soak.sh: MAO_SOAK_DOMAIN = '$domain': must be a DDS domain id 0..232" >&2
  exit 2
fi
bin="${MAO_BIN:-$root/build/bin}"
for tool in mao-homology mao-actuator mao-controller mao-sensor-bridge mao-scenario-player mao-monitor; do
  if [ ! -x "$bin/$tool" ]; then echo "soak.sh: $bin/$tool: not built (deploy/setup.sh build)" >&2; exit 2; fi
done
out="${MAO_OUT:-$root/out/soak}"
mkdir -p "$out"
export CYCLONEDDS_URI="file://${MAO_DDS_CONFIG:-$root/deploy/cyclonedds-loopback.xml}"
source "$root/deploy/loop-services.sh"
trap mao_loop_stop EXIT
trap 'exit 130' INT TERM

limit_kib=1024
echo "soak: 1 kHz (paper profile, 1 ms), $seconds s, RSS every $every s, domain $domain; limit: growth <= 1 MiB after the first minute"
common=(--domain "$domain" --profile nobeyama45m-paper --sample-interval 0.001 --enable --heartbeat 1)
mao_loop_start "$out" "" "${common[@]}"
"$bin/mao-monitor" --domain "$domain" --interval 60 --duration "$((seconds + 30))" > "$out/monitor.log" 2>&1 &
pids+=($!); pid_names+=(monitor)

rss_kib() { awk '/^VmRSS:/ {print $2}' "/proc/$1/status" 2>/dev/null || true; }

count=${#pids[@]}
names=("${pid_names[@]}")  # mao_loop_stop clears pid_names
declare -a at_minute largest last
echo "t_s,${names[*]}" | tr ' ' ',' > "$out/rss.csv"
start=$SECONDS
next=0
died=""
while :; do
  t=$((SECONDS - start))
  row="$t"
  for ((i = 0; i < count; i++)); do
    r="$(rss_kib "${pids[$i]}")"
    if [ -z "$r" ]; then died="${names[$i]}"; break; fi
    row="$row,$r"
    last[$i]=$r
    if [ "$t" -ge 60 ]; then
      [ -n "${at_minute[$i]:-}" ] || at_minute[$i]=$r
      if [ -z "${largest[$i]:-}" ] || [ "$r" -gt "${largest[$i]}" ]; then largest[$i]=$r; fi
    fi
  done
  [ -z "$died" ] || break
  echo "$row" >> "$out/rss.csv"
  [ "$t" -lt "$seconds" ] || break
  next=$((next + every))
  [ "$next" -le "$seconds" ] || next=$seconds
  while [ $((SECONDS - start)) -lt "$next" ]; do sleep 0.2; done
done

# The loop's own figures over the run, before the processes go.
echo "last monitor report (rates over its interval):"
awk '/^--- interval/ {block = ""} {block = block $0 "\n"} END {printf "%s", block}' "$out/monitor.log" |
  grep -E "^--- interval|mao_epl |mao_command |latency" | sed 's/^/  /' || true
mao_loop_stop
echo "the services' own latency figures over the whole run (bounded histograms):"
grep -h "latency EPL sample" "$out/controller.log" "$out/actuator.log" | sed 's/^.*\] /  /' || true

if [ -n "$died" ]; then
  echo "soak.sh: $died exited during the soak at t = $((SECONDS - start)) s (log: $out/$died.log)" >&2
  exit 1
fi
printf "\n%-16s %12s %14s %12s %12s\n" process "RSS at 1 min" "largest after" "at end" growth
status=0
for ((i = 0; i < count; i++)); do
  growth=$((largest[i] - at_minute[i]))
  verdict=ok
  if [ "$growth" -gt "$limit_kib" ]; then verdict="GREW more than 1 MiB"; status=1; fi
  printf "%-16s %8.1f MiB %10.1f MiB %8.1f MiB %+8.2f MiB  %s\n" "${names[$i]}" \
    "$(awk "BEGIN{print ${at_minute[$i]}/1024}")" "$(awk "BEGIN{print ${largest[$i]}/1024}")" \
    "$(awk "BEGIN{print ${last[$i]}/1024}")" "$(awk "BEGIN{print $growth/1024}")" "$verdict"
done
echo "samples: $out/rss.csv"
exit "$status"
