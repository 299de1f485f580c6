#!/usr/bin/env bash
# deploy/run-hosts.sh reused: its arguments are checked (exit 2 naming the bad
# one, before anything is made), and two runs with other prefixes, domains
# and output directories run side by side without touching each other: both
# finish, each saw its own loop on its own domain and nothing of the other's,
# a third run on a prefix or output directory in use is refused, and no
# namespace of either is left. The argument checks run anywhere; the two runs
# need root and ip(8) (exit 77, skipped, otherwise).
#   tests/deploy/run_hosts_test.sh SOURCE_DIR
set -uo pipefail
root="$1"
script="$root/deploy/run-hosts.sh"
work="$(mktemp -d /tmp/mao-run-hosts-test.XXXXXX)"
pids=()
cleanup() {
  for pid in "${pids[@]}"; do kill -TERM "$pid" 2> /dev/null || true; done
  wait 2> /dev/null || true
  if [ -n "${MAO_TEST_KEEP:-}" ]; then echo "kept $work"; else rm -rf "$work"; fi
}
trap cleanup EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

# refused WORDS ARGS...: run-hosts.sh ARGS exits 2 saying WORDS.
refused() {
  local words="$1" output rc
  shift
  output="$("$script" "$@" 2>&1)"
  rc=$?
  if [ "$rc" -ne 2 ] || ! grep -qF -- "$words" <<< "$output"; then
    fail "run-hosts.sh $* exited $rc, expected 2 saying \"$words\": $output"
  fi
}
refused "prefix 'Bad_Prefix'" --prefix Bad_Prefix --out "$work/x"
refused "prefix 'a-prefix-longer-than-16'" --prefix a-prefix-longer-than-16 --out "$work/x"
refused "domain '231': a DDS domain id 0..230" --domain 231 --out "$work/x"
refused "domain '12a'" --domain 12a --out "$work/x"
refused "--domain needs a value" --domain
refused "unknown argument '--site'" --site x
MAO_DOMAIN=-1 refused "domain '-1'" --out "$work/x"
MAO_HOSTS_PREFIX=UPPER refused "prefix 'UPPER'" --out "$work/x"
mkdir -p "$work/mine" && echo keep > "$work/mine/notes.txt"
refused "is not an earlier run's output" --out "$work/mine"
[ -f "$work/mine/notes.txt" ] || fail "run-hosts.sh emptied a directory that was not its output"
[ ! -e "$work/x" ] || fail "a refused run made its output directory"
if [ "$(id -u)" != 0 ] || ! command -v ip > /dev/null; then
  [ "$failures" -eq 0 ] || exit 1
  echo "two runs side by side need root and ip(8) (network namespaces): skipped"
  exit 77
fi

# Two runs side by side (each about 40 s), a third refused while they run.
timeout -s KILL 150 "$script" --prefix mrt-a --domain 131 --out "$work/a" > "$work/a.txt" 2>&1 &
pids+=($!)
a=$!
MAO_HOSTS_PREFIX=mrt-b MAO_DOMAIN=132 MAO_OUT="$work/b" timeout -s KILL 150 "$script" > "$work/b.txt" 2>&1 &
pids+=($!)
b=$!
sleep 5
refused "prefix 'mrt-a' is in use" --prefix mrt-a --out "$work/c"
refused "is in use by another run-hosts.sh" --prefix mrt-c --out "$work/b"
wait "$a"; rc_a=$?
wait "$b"; rc_b=$?
pids=()
for run in a:131:132:$rc_a b:132:131:$rc_b; do
  IFS=: read -r name domain other rc <<< "$run"
  report="$work/$name.txt"
  [ "$rc" -eq 0 ] || fail "run $name exited $rc: $(tail -20 "$report")"
  grep -q "DDS domain $domain\$" "$report" || fail "run $name did not say it runs on domain $domain"
  # Every instance of the run on its domain, none on the other's.
  grep -l -- "--domain $domain" "$work/$name"/site/*/instances/*.env > /dev/null || fail "run $name: no instance on domain $domain"
  if grep -l -- "--domain $other" "$work/$name"/site/*/instances/*.env; then fail "run $name: instances on the other run's domain $other"; fi
  grep -q "domain $domain" "$work/$name/logs/controller.log" || fail "run $name: the controller did not join domain $domain: $(head -5 "$work/$name/logs/controller.log")"
  # maoctl on the run's operator host saw the run's loop (four services, once each).
  status="$(sed -n '/maoctl status (operator host), the loop up/,/the paper/p' "$report")"
  for c in controller actuator sensor-bridge homology; do
    [ "$(grep -c "^ *$c " <<< "$status")" -eq 1 ] || fail "run $name: maoctl status did not show $c once: $status"
  done
  [ -s "$work/$name/record/run.csv" ] || fail "run $name: no recording in its own output directory"
  grep -q "namespaces removed" "$report" || fail "run $name did not remove its namespaces"
done
left="$(ip netns list | grep -E '^mrt-[abc]-' || true)"
[ -z "$left" ] || fail "namespaces left behind: $left"
[ "$failures" -eq 0 ] || exit 1
echo "two runs side by side (prefixes mrt-a, mrt-b; domains 131, 132): both done, each its own loop; a third refused"
