#!/usr/bin/env bash
# The distributed loop on one host: the five services as separate processes
# on Cyclone DDS (loopback-only configuration), the live monitor, and the
# recorder; the scenario player plays the paper's scenario through it.
#   deploy/run-loop.sh            (after deploy/setup.sh build, or via deploy/run.sh)
# Environment: MAO_PROFILE (nobeyama45m-paper), MAO_SCENARIO (paper),
# MAO_INTERVAL (loop period, 0.01 s), MAO_DOMAIN (0), MAO_DDS_CONFIG (a
# Cyclone XML file; default deploy/cyclonedds-loopback.xml), MAO_OUT (out/loop).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="$root/build/bin"
profile="${MAO_PROFILE:-nobeyama45m-paper}"
scenario="${MAO_SCENARIO:-paper}"
interval="${MAO_INTERVAL:-0.01}"
domain="${MAO_DOMAIN:-0}"
out="${MAO_OUT:-$root/out/loop}"
config="${MAO_DDS_CONFIG:-$root/deploy/cyclonedds-loopback.xml}"
export CYCLONEDDS_URI="file://$config"
mkdir -p "$out/logs"

pids=()
cleanup() {
  for pid in "${pids[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap cleanup EXIT
trap 'exit 130' INT TERM

common=(--domain "$domain" --profile "$profile" --sample-interval "$interval" --enable)
echo "mao loop: profile $profile, scenario $scenario, period $interval s, domain $domain, DDS $config"
echo "          logs in $out/logs"
for service in homology actuator controller sensor-bridge; do
  "$bin/mao-$service" "${common[@]}" > "$out/logs/$service.log" 2>&1 &
  pids+=($!)
done
"$bin/mao-record" --domain "$domain" --out "$out" --plot > "$out/logs/record.log" 2>&1 &
recorder=$!
"$bin/mao-monitor" --domain "$domain" --interval 5 &
pids+=($!)
sleep 2  # discovery
"$bin/maoctl" status --domain "$domain" --wait 1 || true
"$bin/mao-scenario-player" "${common[@]}" --scenario "$scenario" > "$out/logs/scenario-player.log" 2>&1
sleep 0.5
"$bin/maoctl" status --domain "$domain" --wait 1 || true
kill -INT "$recorder" 2>/dev/null || true
wait "$recorder" || true
tail -n 3 "$out/logs/record.log"
echo "wrote $out/run.csv and $out/run.png (recorded through DDS; SI metres)"
