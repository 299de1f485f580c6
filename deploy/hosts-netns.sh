#!/usr/bin/env bash
# Several hosts on this one machine, made with network namespaces (root, iproute2):
# one namespace per host of a site, its interface a veth into a bridge that
# lives in a namespace of its own, its address from the site (a private test
# range, 10.231.0.0/16 or 10.232.0.0/16 only - netns-test.toml's and
# netns-instruments.toml's: it exists inside the namespaces and nowhere else).
# Nothing is added to the machine's own namespace.
#
#   deploy/hosts-netns.sh up PREFIX HOSTS_TSV     make PREFIX-br and PREFIX-<host> per host of HOSTS_TSV
#   deploy/hosts-netns.sh down PREFIX HOSTS_TSV   remove them (every namespace this made, and so its links)
#   deploy/hosts-netns.sh partition PREFIX HOST   the host's link down (at the bridge)
#   deploy/hosts-netns.sh rejoin PREFIX HOST      and up again
#   deploy/hosts-netns.sh limit PREFIX HOST RATE  tbf on the host's interface, both ways (e.g. 500kbit)
#   deploy/hosts-netns.sh unlimit PREFIX HOST
# HOSTS_TSV is mao-site's hosts.tsv (name, interface, address, participants).
# The caller removes what `up` made with `down`, on every exit (a trap);
# `up` first removes leftovers of an earlier run with the same PREFIX.
# Exit codes: 0 done, 1 a command failed, 2 bad arguments, 77 not root or no ip(8).
set -euo pipefail

usage() { sed -n '2,16p' "$0" >&2; exit 2; }
[ $# -ge 2 ] || usage
command="$1" prefix="$2"
[[ "$prefix" =~ ^[a-z0-9-]{1,16}$ ]] || { echo "hosts-netns.sh: prefix '$prefix': a-z, 0-9, '-', at most 16" >&2; exit 2; }
if [ "$(id -u)" != 0 ] || ! command -v ip > /dev/null; then
  echo "hosts-netns.sh: needs root and ip(8) (iproute2) to make network namespaces" >&2
  exit 77
fi
br="$prefix-br"

hosts() {  # name interface address, from the TSV
  grep -v '^#' "$1" | awk -F'\t' 'NF >= 3 { print $1, $2, $3 }'
}
host_index() {  # the bridge-side link of HOST is b<index>
  local i=0 name
  while read -r name _; do
    if [ "$name" = "$2" ]; then echo "$i"; return; fi
    i=$((i + 1))
  done < <(hosts "$1")
  echo "hosts-netns.sh: no host '$2'" >&2
  exit 2
}
down() {
  local tsv="$1"
  [ -f "$tsv" ] && while read -r name _; do ip netns del "$prefix-$name" 2> /dev/null || true; done < <(hosts "$tsv")
  ip netns del "$br" 2> /dev/null || true
}

case "$command" in
  up)
    [ $# -eq 3 ] && [ -f "$3" ] || usage
    tsv="$3"
    down "$tsv"
    ip netns add "$br"
    ip -n "$br" link add br0 type bridge
    ip -n "$br" link set br0 up
    i=0
    while read -r name interface address; do
      [[ "$address" =~ ^10\.23[12]\.[0-9]+\.[0-9]+$ ]] || {
        echo "hosts-netns.sh: host $name: address $address is not in the test ranges 10.231.0.0/16, 10.232.0.0/16" >&2
        exit 2
      }
      ns="$prefix-$name"
      ip netns add "$ns"
      ip -n "$ns" link set lo up
      ip -n "$ns" link add "$interface" type veth peer name "b$i" netns "$br"
      ip -n "$ns" addr add "$address/16" dev "$interface"
      ip -n "$ns" link set "$interface" up
      ip -n "$br" link set "b$i" master br0
      ip -n "$br" link set "b$i" up
      i=$((i + 1))
    done < <(hosts "$tsv")
    ;;
  down)
    [ $# -eq 3 ] || usage
    down "$3"
    ;;
  partition | rejoin)
    [ $# -eq 3 ] || usage
    # The TSV is found through the namespaces: the link is b<index> in PREFIX-br.
    tsv="${MAO_HOSTS_TSV:?set MAO_HOSTS_TSV to the hosts.tsv given to up}"
    link="b$(host_index "$tsv" "$3")"
    ip -n "$br" link set "$link" "$([ "$command" = partition ] && echo down || echo up)"
    ;;
  limit)
    [ $# -eq 4 ] || usage
    tsv="${MAO_HOSTS_TSV:?set MAO_HOSTS_TSV to the hosts.tsv given to up}"
    interface="$(hosts "$tsv" | awk -v h="$3" '$1 == h { print $2 }')"
    link="b$(host_index "$tsv" "$3")"
    # Egress of the host's interface (what it sends) and of its bridge port (what it receives).
    ip netns exec "$prefix-$3" tc qdisc replace dev "$interface" root tbf rate "$4" burst 16kbit latency 50ms
    ip netns exec "$br" tc qdisc replace dev "$link" root tbf rate "$4" burst 16kbit latency 50ms
    ;;
  unlimit)
    [ $# -eq 3 ] || usage
    tsv="${MAO_HOSTS_TSV:?set MAO_HOSTS_TSV to the hosts.tsv given to up}"
    interface="$(hosts "$tsv" | awk -v h="$3" '$1 == h { print $2 }')"
    link="b$(host_index "$tsv" "$3")"
    ip netns exec "$prefix-$3" tc qdisc del dev "$interface" root 2> /dev/null || true
    ip netns exec "$br" tc qdisc del dev "$link" root 2> /dev/null || true
    ;;
  *) usage ;;
esac
