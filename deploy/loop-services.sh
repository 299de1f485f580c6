# Sourced by the scripts that run the distributed loop on one host for a
# measurement (deploy/bench-latency.sh, deploy/soak.sh): starting its five
# services on the loopback DDS configuration and stopping them again.
#   source "$root/deploy/loop-services.sh"
# Needs `bin` (the build's bin folder). Keeps the PIDs it starts in the
# caller's array `pids` and their names in `pid_names`, in the order homology,
# actuator, controller, sensor-bridge, scenario-player.

export CYCLONEDDS_URI="${CYCLONEDDS_URI:-file://$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/cyclonedds-loopback.xml}"
pids=()
pid_names=()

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
  "$bin/mao-homology" "${common[@]}" > "$dir/homology$suffix.log" 2>&1 &
  pids+=($!); pid_names+=(homology)
  local service
  for service in actuator controller sensor-bridge; do
    "$bin/mao-$service" "${common[@]}" "${path[@]}" > "$dir/$service$suffix.log" 2>&1 &
    pids+=($!); pid_names+=("$service")
  done
  "$bin/mao-scenario-player" "${common[@]}" --scenario paper --loop > "$dir/scenario-player$suffix.log" 2>&1 &
  pids+=($!); pid_names+=(scenario-player)
}
