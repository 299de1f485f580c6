# Sourced by the scripts that run the distributed loop on one host for a
# measurement (deploy/bench-latency.sh, deploy/soak.sh): starting its five
# services on the loopback DDS configuration and stopping them again.
#   source "$root/deploy/loop-services.sh"
# Needs `bin` (the build's bin folder). Keeps the PIDs it starts in the
# caller's array `pids` and their names in `pid_names`, in the order homology,
# actuator, controller, sensor-bridge, scenario-player.
# With MAO_KEYSTORE set (a keystore made by deploy/mao-keystore), each service
# runs secured under its own identity: CYCLONEDDS_URI plus
# $MAO_KEYSTORE/<service>.xml (README, "DDS Security").

export CYCLONEDDS_URI="${CYCLONEDDS_URI:-file://$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/cyclonedds-loopback.xml}"
pids=()
pid_names=()

# The CYCLONEDDS_URI for identity $1.
mao_uri() {
  if [ -n "${MAO_KEYSTORE:-}" ]; then echo "$CYCLONEDDS_URI,file://$MAO_KEYSTORE/$1.xml"; else echo "$CYCLONEDDS_URI"; fi
}

# Every process in `pids` gets SIGTERM, then is waited for.
mao_loop_stop() {
  for pid in "${pids[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  wait 2>/dev/null || true
  pids=()
  pid_names=()
}

# mao_loop_start LOG_DIR LOG_SUFFIX COMMON_ARGS... [-- LOOP_PATH_ARGS...]
# COMMON_ARGS go to every service (--domain, --profile, --sample-interval,
# --enable, ...); LOOP_PATH_ARGS only to the loop's path (sensor bridge,
# controller, actuator; e.g. --cpus). The player plays the paper scenario,
# looping. Logs: LOG_DIR/<service>LOG_SUFFIX.log.
mao_loop_start() {
  local dir="$1" suffix="$2"
  shift 2
  local common=() path=()
  while [ $# -gt 0 ] && [ "$1" != -- ]; do common+=("$1"); shift; done
  if [ $# -gt 0 ]; then shift; path=("$@"); fi
  CYCLONEDDS_URI="$(mao_uri homology)" "$bin/mao-homology" "${common[@]}" > "$dir/homology$suffix.log" 2>&1 &
  pids+=($!); pid_names+=(homology)
  local service
  for service in actuator controller sensor-bridge; do
    CYCLONEDDS_URI="$(mao_uri "$service")" "$bin/mao-$service" "${common[@]}" "${path[@]}" > "$dir/$service$suffix.log" 2>&1 &
    pids+=($!); pid_names+=("$service")
  done
  CYCLONEDDS_URI="$(mao_uri scenario-player)" "$bin/mao-scenario-player" "${common[@]}" --scenario paper --loop > "$dir/scenario-player$suffix.log" 2>&1 &
  pids+=($!); pid_names+=(scenario-player)
}
