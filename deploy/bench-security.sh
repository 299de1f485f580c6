#!/usr/bin/env bash
# The distributed loop plain and under DDS Security in the same run: EPL
# sample publication -> the actuator applying the command (mao-monitor's
# figure, and the actuator's own), and each service's CPU, at 100 Hz and
# 1 kHz. Secured: every service under its own identity from a keystore made
# here in a temporary directory (deploy/mao-keystore; authentication, and
# discovery, liveliness and data encrypted), the monitor under its own.
# Needs the Release build (deploy/setup.sh build).
#   deploy/bench-security.sh [SECONDS per rate and mode, default 30]
# Domains 133 (plain) and 134 (secured); loopback only.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="$root/build/bin"
seconds="${1:-30}"
case "$seconds" in ''|*[!0-9]*) echo "usage: deploy/bench-security.sh [SECONDS]" >&2; exit 2 ;; esac
out="$root/out/bench-security"
mkdir -p "$out"
export CYCLONEDDS_URI="file://$root/deploy/cyclonedds-loopback.xml"
plain_uri="$CYCLONEDDS_URI"
source "$root/deploy/loop-services.sh"
keystore="$(mktemp -d /tmp/mao-bench-keystore.XXXXXX)"
cleanup() { mao_loop_stop; rm -rf "$keystore"; }
trap cleanup EXIT
"$root/deploy/mao-keystore" create "$keystore/ks" --domains 130-139 \
  --only homology,actuator,controller,sensor-bridge,scenario-player,monitor > "$out/keystore.log"

echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(free -g | awk '/Mem/{print $2}') GiB; $(date -u +%FT%TZ)"
summary=()
for rate in 100 1000; do
  interval=$(awk "BEGIN{print 1/$rate}")
  for mode in plain secured; do
    if [ "$mode" = secured ]; then
      export MAO_KEYSTORE="$keystore/ks"; domain=134
      monitor_uri="$plain_uri,file://$MAO_KEYSTORE/monitor.xml"
    else
      unset MAO_KEYSTORE; domain=133; monitor_uri="$plain_uri"
    fi
    echo
    echo "== ${rate} Hz, $mode, ${seconds} s"
    mao_loop_start "$out" "-$rate-$mode" --domain "$domain" --profile nobeyama45m-paper \
      --sample-interval "$interval" --enable --heartbeat 1
    sleep 4
    CYCLONEDDS_URI="$monitor_uri" "$bin/mao-monitor" --domain "$domain" --interval "$seconds" \
      --duration "$((seconds + 1))" > "$out/monitor-$rate-$mode.log" 2>&1 || true
    awk '/^--- interval/ {n++} n == 1' "$out/monitor-$rate-$mode.log" |
      grep -iE "latency|mao_epl |mao_command " | sed 's/^/  /'
    cpu=""
    for i in "${!pids[@]}"; do
      c=$(ps -o %cpu= -p "${pids[$i]}" | xargs)
      echo "  ${pid_names[$i]}: CPU $c %"
      cpu="$cpu ${pid_names[$i]}=$c%"
    done
    mao_loop_stop
    applied=$(grep "latency EPL sample" "$out/actuator-$rate-$mode.log" | sed 's/^.*\] //')
    echo "  actuator: $applied"
    summary+=("$rate Hz $mode: $applied;$cpu")
  done
done
echo
echo "== summary (actuator's own EPL -> applied latency; CPU % of one core, average since start)"
printf '%s\n' "${summary[@]}"
