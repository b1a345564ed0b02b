#!/usr/bin/env bash
# Out-of-core photon maps (issue "Scale", item 4): build a map larger than
# the memory budget and render a frame and a cube from it, recording wall
# time and peak RSS (/usr/bin/time -v) of each step, against the same
# photons traced as SHARDS in-memory maps (progressive passes of
# PHOTONS/SHARDS photons, each traced, built and written whole).
#
# The issue's target (do not run casually: hours of this 2-core machine,
# 56 GB of disk for the map, built in place):
#   PHOTONS=2000m MEM=8G scripts/bench_ooc.sh
# A scaled run that must still split on disk (50M photons = 1.4 GB > 512 MiB):
#   PHOTONS=50m MEM=512M scripts/bench_ooc.sh
#
# Variables: PHOTONS (default 2000m), MEM (8G), SHARDS (10), FRAME (512),
# CUBE (256), BINS (300), N (photons per estimate, 200), OUT (a work
# directory, default /work/bench-ooc), BIN (the slowlight binary),
# SKIP_BASELINE=1 to leave out the in-memory maps, KEEP_MAP=1 to keep the
# out-of-core map (it is removed at the end otherwise).
set -euo pipefail
cd "$(dirname "$0")/.."
PHOTONS=${PHOTONS:-2000m}
MEM=${MEM:-8G}
SHARDS=${SHARDS:-10}
FRAME=${FRAME:-512}
CUBE=${CUBE:-256}
BINS=${BINS:-300}
N=${N:-200}
OUT=${OUT:-/work/bench-ooc}
BIN=${BIN:-$PWD/target/release/slowlight}
RAD=$PWD/examples/cornell/cornell.rad
VF=$PWD/examples/cornell/cornell.vf
C=2.99792458e11
mkdir -p "$OUT"
LOG=$OUT/results.txt
: > "$LOG"

count() { # 50m -> 50000000
  local v=${1,,}
  case $v in
    *g) echo $(( ${v%g} * 1000000000 ));;
    *m) echo $(( ${v%m} * 1000000 ));;
    *k) echo $(( ${v%k} * 1000 ));;
    *) echo "$v";;
  esac
}
NP=$(count "$PHOTONS")
need=$(( NP * 28 / 1000000000 + 1 ))
avail=$(df -BG --output=avail "$OUT" | tail -1 | tr -dc 0-9)
echo "disk: $avail GB free in $OUT, the build needs about $need GB (the map)" | tee -a "$LOG"
if (( avail < need )); then echo "not enough disk" >&2; exit 1; fi

# step NAME CMD…: runs CMD under /usr/bin/time -v, logs wall time and peak RSS.
step() {
  local name=$1; shift
  /usr/bin/time -v "$@" > "$OUT/$name.out" 2> "$OUT/$name.err" || { cat "$OUT/$name.err" >&2; exit 1; }
  local wall rss
  wall=$(grep "Elapsed (wall clock)" "$OUT/$name.err" | awk '{print $NF}')
  rss=$(grep "Maximum resident set size" "$OUT/$name.err" | awk '{print $NF}')
  printf '%-22s wall %10s  peak RSS %8.1f MB\n' "$name" "$wall" "$(echo "$rss / 1024" | bc -l)" | tee -a "$LOG"
}

echo "PHOTONS=$PHOTONS MEM=$MEM SHARDS=$SHARDS frame ${FRAME}² cube ${CUBE}²x$BINS N=$N ($(nproc) cores, $(date -u +%F))" | tee -a "$LOG"

step ooc-build "$BIN" --mem "$MEM" mkpmap -apt "$OUT/ooc.tpm" "$PHOTONS" $C -fo+ -v "$RAD"
grep "out of core\|timings" "$OUT/ooc-build.err" | tee -a "$LOG"
step ooc-frame "$BIN" --mem "$MEM" render "$OUT/ooc.tpm" "$RAD" -vf "$VF" -x "$FRAME" -y "$FRAME" -N "$N" -o "$OUT/frame.hdr" -o "$OUT/frame.png"
step ooc-cube "$BIN" --mem "$MEM" render "$OUT/ooc.tpm" "$RAD" -vf "$VF" -x "$CUBE" -y "$CUBE" -N "$N" --times 0..15ns:"$BINS" -o "$OUT/cube.npy" -o "$OUT/cube-sheet.png"

if [[ -z ${SKIP_BASELINE:-} ]]; then
  per=$(( NP / SHARDS ))
  t0=$(date +%s.%N)
  for ((k = 0; k < SHARDS; k++)); do
    step "in-memory-pass-$k" "$BIN" mkpmap -apt "$OUT/pass-$k.tpm" "$per" $C -fo+ --pass "$k" "$RAD"
    rm -f "$OUT/pass-$k.tpm"
  done
  t1=$(date +%s.%N)
  echo "in-memory maps: $SHARDS x $per photons in $(echo "$t1 - $t0" | bc) s" | tee -a "$LOG"
fi
[[ -n ${KEEP_MAP:-} ]] || rm -f "$OUT/ooc.tpm"
echo "results in $LOG"
