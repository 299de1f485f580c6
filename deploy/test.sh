#!/usr/bin/env bash
# The test job: install what is missing, then build and run the whole suite
# twice - under AddressSanitizer + UndefinedBehaviorSanitizer with -Werror
# (build-asan/, Debug), and optimised (build/, Release, as shipped).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
jobs="$(nproc 2>/dev/null || echo 2)"
cd "$root"

echo "== build-asan: Debug, -fsanitize=address,undefined, -Werror"
deploy/setup.sh build-asan -DCMAKE_BUILD_TYPE=Debug -DMAO_SANITIZE=address,undefined \
  -DMAO_WERROR=ON -DMAO_BUILD_BENCHMARKS=OFF > build-asan.log 2>&1 || { tail -80 build-asan.log; exit 1; }
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan -j "$jobs" --output-on-failure --timeout 600

echo "== build: Release"
deploy/setup.sh build > build.log 2>&1 || { tail -80 build.log; exit 1; }
ctest --test-dir build -j "$jobs" --output-on-failure --timeout 600
