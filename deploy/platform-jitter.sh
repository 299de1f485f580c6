#!/usr/bin/env bash
# Can this host hold the loop's deadlines? Measures the platform's own timer
# wake-up jitter at the loop's period with cyclictest (Debian's rt-tests),
# nothing of mao running: a thread per CPU (or per CPU of LIST) sleeps until
# the next period, over and over, and the script counts how many wake-ups came
# later than the slack between the loop's period T and its EPL deadline
# (1.5 T, the controller's default): 0.5 T. A wake-up that late is a missed
# deadline for any program on this host, whatever its code.
#   deploy/platform-jitter.sh RATE_HZ SECONDS [CPU LIST, default all] [RT PRIORITY, default 0]
#   deploy/platform-jitter.sh --from LOG RATE_HZ   (count in a cyclictest -h output taken before)
# RT PRIORITY > 0 runs cyclictest under SCHED_FIFO at that priority (as the
# services' --realtime-priority), else SCHED_OTHER (as the services by default).
# Prints one line per thread; exits 0 when no wake-up was 0.5 T late, 1 when
# some were, 2 on bad arguments or without cyclictest. Its full histogram is
# left in out/bench/cyclictest-RATE.log.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
usage() { echo "usage: $0 RATE_HZ SECONDS [CPU LIST] [RT PRIORITY] | --from LOG RATE_HZ" >&2; exit 2; }
from=""
if [ "${1:-}" = --from ]; then
  [ $# -eq 3 ] || usage
  from="$2"
  [ -r "$from" ] || { echo "platform-jitter: --from '$from': no such readable file" >&2; exit 2; }
  set -- "$3" 1
fi
[ $# -ge 2 ] && [ $# -le 4 ] || usage
rate="$1" seconds="$2" cpus="${3:-}" rt="${4:-0}"
[[ "$rate" =~ ^[0-9]+$ ]] && [ "$rate" -ge 1 ] && [ "$rate" -le 100000 ] ||
  { echo "platform-jitter: RATE_HZ '$rate': a whole number of Hz, 1..100000" >&2; exit 2; }
[[ "$seconds" =~ ^[0-9]+$ ]] && [ "$seconds" -ge 1 ] ||
  { echo "platform-jitter: SECONDS '$seconds': a whole number of seconds, at least 1" >&2; exit 2; }
[[ -z "$cpus" || "$cpus" =~ ^[0-9,-]+$ ]] ||
  { echo "platform-jitter: CPU LIST '$cpus': CPU numbers and ranges, e.g. 1 or 0,2-3" >&2; exit 2; }
[[ "$rt" =~ ^[0-9]+$ ]] && [ "$rt" -le 99 ] ||
  { echo "platform-jitter: RT PRIORITY '$rt': 0 (SCHED_OTHER) or 1..99 (SCHED_FIFO)" >&2; exit 2; }
[ -n "$from" ] || command -v cyclictest > /dev/null ||
  { echo "platform-jitter: cyclictest not found (Debian package rt-tests; deploy/setup.sh installs it)" >&2; exit 2; }

period_us=$((1000000 / rate))
slack_us=$((period_us / 2))
sched=(--policy=other)  # (-p would switch cyclictest to SCHED_FIFO)
if [ "$rt" -gt 0 ]; then sched=(-p "$rt" --policy=fifo); fi
threads=(-t -a)  # a thread on each CPU, pinned to it
if [ -n "$cpus" ]; then threads=(-t -a "$cpus"); fi
if [ -n "$from" ]; then
  log="$from"
  echo "platform timer jitter in $from, counted against T = ${period_us} us:"
else
  out="$root/out/bench"
  mkdir -p "$out"
  log="$out/cyclictest-$rate.log"
  # Histogram up to 10 ms (or T if longer); later wake-ups are counted as overflows.
  bins=$((period_us > 10000 ? period_us : 10000))
  cyclictest -q -m "${threads[@]}" "${sched[@]}" -i "$period_us" -D "$seconds" -h "$bins" > "$log" 2>&1 ||
    { echo "platform-jitter: cyclictest failed:" >&2; tail -5 "$log" >&2; exit 2; }
  echo "platform timer jitter: cyclictest, $([ "$rt" -gt 0 ] && echo "SCHED_FIFO $rt" || echo "SCHED_OTHER"), a thread per CPU${cpus:+ of $cpus} woken every ${period_us} us for ${seconds} s:"
fi
awk -v slack="$slack_us" -v period="$period_us" '
  /^[0-9]/ { for (i = 2; i <= NF; ++i) { n[i] += $i; if ($1 + 0 >= slack) late[i] += $i; if ($1 + 0 >= period) later[i] += $i } }
  /^# Max Latencies:/ { for (i = 4; i <= NF; ++i) max[i - 2] = $i + 0 }
  /^# Histogram Overflows:/ { for (i = 4; i <= NF; ++i) over[i - 2] = $i + 0 }
  END {
    bad = 0
    for (i = 2; i in n; ++i) {
      printf "  thread %d: %d wake-ups, %d late by >= %d us (0.5 T: a deadline miss), %d by >= %d us (T), max %.3f ms\n",
             i - 2, n[i] + over[i], late[i] + over[i], slack, later[i] + over[i], period, max[i] / 1000
      if (late[i] + over[i] > 0) bad = 1
    }
    if (i == 2) { print "  (no histogram in the cyclictest output)"; exit 2 }
    exit bad
  }' "$log"
