#!/usr/bin/env bash
# Same-run speed of two slowlight binaries: runs OLD and NEW alternately N
# times each with the same arguments (from the current folder) and prints
# their user CPU seconds and the ratios new/old of the fastest and of the
# medians. A measurement helper, not a test.
#
#   scripts/ab.sh OLD_BINARY NEW_BINARY N -- ARGS...
#   scripts/ab.sh /tmp/old/slowlight target/release/slowlight 7 -- mkpmap -fo+ -apt x.tpm 4m 2.99792458e11 examples/cornell/cornell.rad
set -euo pipefail
[ $# -ge 4 ] && [ "$4" = "--" ] || { echo "usage: $0 OLD NEW N -- ARGS..." >&2; exit 2; }
old=$1 new=$2 n=$3; shift 4
times_old=() times_new=()
user() { /usr/bin/time -f %U "$@" >/dev/null 2>/tmp/ab.$$ || { cat /tmp/ab.$$ >&2; exit 1; }; tail -1 /tmp/ab.$$; }
for i in $(seq "$n"); do
  times_old+=("$(user "$old" "$@")")
  times_new+=("$(user "$new" "$@")")
done
rm -f /tmp/ab.$$
python3 - "${times_old[*]}" "${times_new[*]}" <<'PY'
import statistics, sys
old = [float(x) for x in sys.argv[1].split()]
new = [float(x) for x in sys.argv[2].split()]
print("old user s:", " ".join(f"{x:.2f}" for x in old))
print("new user s:", " ".join(f"{x:.2f}" for x in new))
print(f"new/old: fastest {min(new) / min(old):.3f}, median {statistics.median(new) / statistics.median(old):.3f}")
PY
