#!/usr/bin/env bash
# The test job: install what is missing, then build and run the tests.
#   deploy/test.sh          the whole suite once, on the Release tree (build/):
#                           the developers' command, about 10 minutes
#   deploy/test.sh --full   what CI runs (.ci/run): the whole suite three times -
#                           under AddressSanitizer + UndefinedBehaviorSanitizer
#                           with -Werror (build-asan/, Debug), optimised (build/,
#                           Release, as shipped; plus valgrind on the DDS layer
#                           and the control core), and under ThreadSanitizer
#                           (build-tsan/, Debug); then the network parsers are
#                           fuzzed (deploy/fuzz.sh). Tests labelled `system`
#                           (whole-system runs: campaigns, several hosts,
#                           DDS Security) run in the Release tree only: they
#                           judge the system's promises, not the code's
#                           memory or threads, and take minutes each.
#                           Tests labelled `rate` (a test instrument must
#                           sustain a real-time data rate: the correlator
#                           emulator's VDIF) and `unit` (single-threaded pure
#                           code, nothing for TSan to find) are not run under
#                           TSan. A sanitizer tree does not even build the
#                           tests it does not run (tests/CMakeLists.txt,
#                           mao_runs_test); the -LE filters below say the same
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
jobs="$(nproc 2>/dev/null || echo 2)"
cd "$root"

case "${1:-}" in
  "") full=0 ;;
  --full) full=1 ;;
  *) echo "usage: deploy/test.sh [--full]" >&2; exit 2 ;;
esac

if [[ $full == 0 ]]; then
  echo "== build: Release"
  deploy/setup.sh build > build.log 2>&1 || { tail -80 build.log; exit 1; }
  exec ctest --test-dir build -j "$jobs" --output-on-failure --timeout 600
fi

echo "== build-asan: Debug, -fsanitize=address,undefined, -Werror"
deploy/setup.sh build-asan -DCMAKE_BUILD_TYPE=Debug -DMAO_SANITIZE=address,undefined \
  -DMAO_WERROR=ON -DMAO_BUILD_BENCHMARKS=OFF > build-asan.log 2>&1 || { tail -80 build-asan.log; exit 1; }
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan -j "$jobs" --output-on-failure --timeout 600 -LE system

echo "== build: Release"
deploy/setup.sh build > build.log 2>&1 || { tail -80 build.log; exit 1; }
ctest --test-dir build -j "$jobs" --output-on-failure --timeout 600

echo "== valgrind (Release): the DDS layer and the control core"
# The deadline-missed test is left out here: valgrind serialises threads and
# Cyclone's timed events then do not fire within the test's bound.
export CYCLONEDDS_URI="file://$root/deploy/cyclonedds-loopback.xml"
for t in "dds_layer_test --gtest_filter=-*DeadlineMissed*" control_test; do
  # shellcheck disable=SC2086
  timeout 600 valgrind --error-exitcode=99 --leak-check=full --errors-for-leak-kinds=definite,indirect \
    --show-leak-kinds=definite,indirect -q build/bin/$t > "build/valgrind-${t%% *}.log" 2>&1 ||
    { tail -40 "build/valgrind-${t%% *}.log"; exit 1; }
  tail -n 1 "build/valgrind-${t%% *}.log"
done

echo "== build-tsan: Debug, -fsanitize=thread (Cyclone's own races suppressed: deploy/tsan.supp)"
deploy/setup.sh build-tsan -DCMAKE_BUILD_TYPE=Debug -DMAO_SANITIZE=thread -DMAO_BUILD_BENCHMARKS=OFF \
  > build-tsan.log 2>&1 || { tail -80 build-tsan.log; exit 1; }
TSAN_OPTIONS="suppressions=$root/deploy/tsan.supp halt_on_error=1" \
  ctest --test-dir build-tsan -j "$jobs" --output-on-failure --timeout 600 -LE 'system|rate'

echo "== fuzzing (libFuzzer + ASan + UBSan): the VDIF and COSMOS parsers, 30 s each"
deploy/fuzz.sh 30
