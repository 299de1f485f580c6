#!/usr/bin/env bash
# Fuzzes the parsers that take bytes from the network (libFuzzer, clang from
# Debian's packages, with AddressSanitizer + UndefinedBehaviorSanitizer):
#   vdif_fuzz           VDIF decoder, spectrum assembler, estimator, recording reader, feed pattern
#   cosmos_reply_fuzz   every COSMOS reply parser
# each for SECONDS (default 60), keeping its corpus in build-fuzz/corpus-<name>.
# Fails on any crash, sanitizer report or contract breach (the crashing input
# is left in build-fuzz/ as crash-*).
#   deploy/fuzz.sh [SECONDS]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
seconds="${1:-60}"
out="$root/build-fuzz"
mkdir -p "$out"
cd "$root"
flags=(-std=c++20 -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -I common)

build() {  # name sources...
  local name="$1"; shift
  clang++ "${flags[@]}" "$@" -o "$out/$name"
}
build vdif_fuzz -I /usr/include/eigen3 tests/fuzz/vdif_fuzz.cpp common/correlator/*.cpp
build cosmos_reply_fuzz tests/fuzz/cosmos_reply_fuzz.cpp common/cosmos/*.cpp

for name in vdif_fuzz cosmos_reply_fuzz; do
  mkdir -p "$out/corpus-$name"
  echo "== $name: ${seconds} s"
  ( cd "$out" && "./$name" -max_total_time="$seconds" -print_final_stats=1 -artifact_prefix="$out/" \
      "corpus-$name" > "$name.log" 2>&1 ) || { tail -60 "$out/$name.log"; echo "$name FAILED"; exit 1; }
  grep -E "^Done|stat::number_of_executed_units|stat::new_units_added" "$out/$name.log" | sed 's/^/  /'
done
echo "fuzzing: no crash, no sanitizer report"
