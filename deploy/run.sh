#!/usr/bin/env bash
# The main job: install what is missing, build (Release, into build/), and run
# the paper's simulation on the embedded default configuration
# (profile nobeyama45m-paper, scenario paper). Extra arguments go to mao-sim.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/deploy/setup.sh" build > "$root/build.log" 2>&1 || { tail -50 "$root/build.log"; exit 1; }
cd "$root"
exec build/bin/mao-sim --out out/paper "$@"
