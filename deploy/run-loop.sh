#!/usr/bin/env bash
# The distributed loop on one host: the five services as separate processes
# on Cyclone DDS (loopback-only configuration), the live monitor, and the
# recorder; the scenario player plays the paper's scenario through it.
#   deploy/run-loop.sh            (after deploy/setup.sh build, or via deploy/run.sh)
# Environment: MAO_PROFILE (nobeyama45m-paper), MAO_SCENARIO (paper),
# MAO_INTERVAL (loop period, 0.01 s), MAO_DOMAIN (0), MAO_DDS_CONFIG (a
# Cyclone XML file; default deploy/cyclonedds-loopback.xml), MAO_OUT (out/loop).
# MAO_INSTRUMENTS=emulated closes the loop through the real instrument
# interfaces instead, with emulators of both: the correlator emulator sends
# VDIF over UDP (127.0.0.1:MAO_VDIF_PORT, 22222) to the bridge's correlator
# source, and the actuator drives the COSMOS emulator over TCP, whose
# elevation is the only one (defaults then: profile nobeyama45m-paper-mm,
# scenario paper-correlator, period 0.1 s).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="$root/build/bin"
instruments="${MAO_INSTRUMENTS:-simulated}"
if [ "$instruments" = emulated ]; then
  profile="${MAO_PROFILE:-nobeyama45m-paper-mm}"
  scenario="${MAO_SCENARIO:-paper-correlator}"
  interval="${MAO_INTERVAL:-0.1}"
elif [ "$instruments" = simulated ]; then
  profile="${MAO_PROFILE:-nobeyama45m-paper}"
  scenario="${MAO_SCENARIO:-paper}"
  interval="${MAO_INTERVAL:-0.01}"
else
  echo "run-loop.sh: MAO_INSTRUMENTS=$instruments: must be simulated or emulated" >&2
  exit 2
fi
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
actuator_args=()
bridge_args=()
player_args=()
if [ "$instruments" = emulated ]; then
  vdif_port="${MAO_VDIF_PORT:-22222}"
  "$bin/mao-cosmos-emulator" --port 0 --el-start 45 --el-rate 0 > "$out/logs/cosmos-emulator.log" 2>&1 &
  pids+=($!)
  cosmos_port=""
  for _ in $(seq 100); do
    cosmos_port="$(sed -n '1s/^listening 127\.0\.0\.1:\([0-9]*\)$/\1/p' "$out/logs/cosmos-emulator.log")"
    [ -n "$cosmos_port" ] && break
    sleep 0.05
  done
  [ -n "$cosmos_port" ] || { echo "run-loop.sh: the COSMOS emulator did not start" >&2; exit 1; }
  echo "          instruments emulated: COSMOS emulator on 127.0.0.1:$cosmos_port, VDIF on 127.0.0.1:$vdif_port"
  # A fresh emulator holds 0, 0: assumed (logged), and kept in this run's state file.
  actuator_args=(--backend cosmos --cosmos-port "$cosmos_port" --cosmos-assume-zero --cosmos-state-file "$out/cosmos-offsets")
  bridge_args=(--source correlator --vdif-listen "127.0.0.1:$vdif_port")
  # The emulator sends only once it hears the player, and the bridge's first
  # period of spectra is the EPL zero: the lead-in holds w(0) = 0 for 3 s so
  # that this calibration is taken before the scenario moves anything.
  player_args=(--no-elevation --lead-in 3)
fi
"$bin/mao-homology" "${common[@]}" > "$out/logs/homology.log" 2>&1 &
pids+=($!)
"$bin/mao-actuator" "${common[@]}" "${actuator_args[@]}" > "$out/logs/actuator.log" 2>&1 &
pids+=($!)
"$bin/mao-controller" "${common[@]}" > "$out/logs/controller.log" 2>&1 &
pids+=($!)
"$bin/mao-sensor-bridge" "${common[@]}" "${bridge_args[@]}" > "$out/logs/sensor-bridge.log" 2>&1 &
pids+=($!)
if [ "$instruments" = emulated ]; then
  "$bin/mao-correlator-emulator" --domain "$domain" --profile "$profile" --to "127.0.0.1:$vdif_port" \
    --integration-ms 5 --snr 30 > "$out/logs/correlator-emulator.log" 2>&1 &
  pids+=($!)
fi
"$bin/mao-record" --domain "$domain" --out "$out" --plot > "$out/logs/record.log" 2>&1 &
recorder=$!
"$bin/mao-monitor" --domain "$domain" --interval 5 &
pids+=($!)
sleep 2  # discovery
"$bin/maoctl" status --domain "$domain" --wait 1 || true
"$bin/mao-scenario-player" "${common[@]}" --scenario "$scenario" "${player_args[@]}" > "$out/logs/scenario-player.log" 2>&1
sleep 0.5
"$bin/maoctl" status --domain "$domain" --wait 1 || true
kill -INT "$recorder" 2>/dev/null || true
wait "$recorder" || true
tail -n 3 "$out/logs/record.log"
echo "wrote $out/run.csv and $out/run.png (recorded through DDS; SI metres)"
