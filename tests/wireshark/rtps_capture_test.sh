#!/usr/bin/env bash
# tshark decodes mao's DDS traffic as RTPS with the shipped profile
# (deploy/wireshark/profiles/mao), topic names visible from discovery.
# Captures on lo only, DDS domain 143 (UDP ports 43150-43399), while the
# scenario player and the homology service run for 4 s.
#   rtps_capture_test.sh BIN_DIR SOURCE_DIR
# Exit 77 (skipped, saying why) when tshark is not installed or may not
# capture on lo here.
set -euo pipefail
bin="$1"
src="$2"
domain=143
ports="udp portrange $((7400 + 250 * domain))-$((7649 + 250 * domain))"
command -v tshark > /dev/null || { echo "SKIP: tshark is not installed (deploy/packages.txt lists it)"; exit 77; }
work="$(mktemp -d)"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2> /dev/null || true; done
  wait 2> /dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
export CYCLONEDDS_URI="file://$src/deploy/cyclonedds-loopback.xml"
# The shipped profile, as Wireshark finds it in a user's configuration.
mkdir -p "$work/config/wireshark/profiles"
ln -s "$src/deploy/wireshark/profiles/mao" "$work/config/wireshark/profiles/mao"
export XDG_CONFIG_HOME="$work/config"

# -P -l: each captured packet's summary on stdout as it comes, so that the
# test knows when the capture really runs: tshark prints "Capturing on" when
# it has started dumpcap, which on a loaded host may record its first packet
# a second later (a run lost the services' first discovery that way).
probe_port=$((7649 + 250 * domain))  # the domain's last port: no participant index reaches it
timeout 30 tshark -i lo -f "$ports" -a duration:14 -w "$work/loop.pcapng" -P -l > "$work/tshark.log" 2>&1 &
tshark_pid=$!
pids+=("$tshark_pid")
for _ in $(seq 150); do
  grep -q "Capturing on" "$work/tshark.log" && break
  kill -0 "$tshark_pid" 2> /dev/null || break
  sleep 0.1
done
if ! grep -q "Capturing on" "$work/tshark.log"; then
  echo "SKIP: tshark cannot capture on lo here:"
  cat "$work/tshark.log"
  exit 77
fi
# Probe datagrams until one is in the capture (at most 10 s).
for _ in $(seq 100); do
  echo probe > "/dev/udp/127.0.0.1/$probe_port" 2> /dev/null || true
  sleep 0.1
  grep -q "$probe_port" "$work/tshark.log" && break
done
grep -q "$probe_port" "$work/tshark.log" || { echo "FAIL: tshark captured none of its probe datagrams in 10 s"; cat "$work/tshark.log"; exit 1; }
args=(--domain "$domain" --profile nobeyama45m-paper --enable)
timeout 10 "$bin/mao-homology" "${args[@]}" > "$work/homology.log" 2>&1 &
pids+=($!)
timeout 4 "$bin/mao-scenario-player" "${args[@]}" --scenario paper > "$work/player.log" 2>&1 || true
kill "${pids[@]:1}" 2> /dev/null || true
sleep 1
kill -INT "$tshark_pid" 2> /dev/null || true
wait "$tshark_pid" 2> /dev/null || true

read_capture() { tshark -C mao -r "$work/loop.pcapng" "$@" 2> /dev/null; }
frames=$(read_capture -Y "!(udp.dstport == $probe_port)" -T fields -e frame.number | wc -l)
rtps=$(read_capture -Y rtps -T fields -e frame.number | wc -l)
topics=$(read_capture -Y rtps.param.topicName -T fields -e rtps.param.topicName | tr ',' '\n' | sort -u | tr '\n' ' ')
partitions=$(read_capture -Y rtps.param.partition -T fields -e rtps.param.partition | tr ',' '\n' | sort -u | tr '\n' ' ')
samples=$(read_capture -Y rtps -T fields -e _ws.col.Info | grep -c "DATA -> mao_elevation" || true)
echo "frames $frames, RTPS $rtps; topics in discovery: $topics; partitions: $partitions; mao_elevation samples: $samples"
fail=0
# Every frame but Cyclone's one-byte wake-up packets to its own sockets is RTPS.
(( frames > 100 && rtps * 100 >= frames * 95 )) || { echo "FAIL: $rtps of $frames frames decoded as RTPS"; fail=1; }
for t in mao_elevation mao_disturbance mao_homology mao_status mao_operator_command mao_operator_ack; do
  [[ " $topics " == *" $t "* ]] || { echo "FAIL: topic $t not seen in discovery"; fail=1; }
done
[[ " $partitions " == *" nobeyama45m "* ]] || { echo "FAIL: the telescope's partition not seen"; fail=1; }
(( samples >= 20 )) || { echo "FAIL: only $samples mao_elevation samples attributed to their topic"; fail=1; }
exit "$fail"
