#!/usr/bin/env bash
# The main job: install what is missing, build (Release, into build/), then
#  1. the paper's simulation in-process (mao-sim, embedded default
#     configuration: profile nobeyama45m-paper, scenario paper), and
#  2. the same scenario through the distributed system: five services as
#     separate processes on Cyclone DDS (embedded loopback-only configuration),
#     with the live monitor and the recorder (deploy/run-loop.sh; time-scaled
#     paper by default, MAO_PROFILE=nobeyama45m-paper MAO_SCENARIO=paper for
#     the 90 s original), and
#  3. the loop closed through the real instrument interfaces, with emulators
#     of the correlator (VDIF over UDP) and of COSMOS (TCP) (run-loop.sh with
#     MAO_INSTRUMENTS=emulated).
# Extra arguments go to mao-sim.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/deploy/setup.sh" build > "$root/build.log" 2>&1 || { tail -50 "$root/build.log"; exit 1; }
cd "$root"
echo "== 1. batch simulation (mao-sim)"
build/bin/mao-sim --out out/paper "$@"
echo
echo "== 2. distributed loop (five DDS services, monitor, recorder)"
MAO_PROFILE="${MAO_PROFILE:-nobeyama45m-paper-fast}" MAO_SCENARIO="${MAO_SCENARIO:-paper-fast}" \
  deploy/run-loop.sh
echo
echo "== 3. the loop through the instrument interfaces (correlator and COSMOS emulators)"
MAO_INSTRUMENTS=emulated MAO_OUT="$root/out/instruments" MAO_PROFILE= MAO_SCENARIO= deploy/run-loop.sh
