#!/usr/bin/env bash
# Per-shard costs for the scale-on-paper estimate in docs/scale.md: one
# mkpmap shard of the office, a merge-maps of 4 shards, 4 row shards of a
# cube and their merge, each under /usr/bin/time (wall s, peak RSS KB).
# Usage: SLOWLIGHT=target/release/slowlight OFFICE=/path/to/office bash scripts/bench_scale.sh OUTDIR
set -euo pipefail
SL=$(realpath "${SLOWLIGHT:-target/release/slowlight}")
OFFICE=${OFFICE:?set OFFICE to the office scene folder (radiance-tests/office)}
OUT=$(realpath -m "${1:?output folder}")
mkdir -p "$OUT"
cd "$OFFICE"
export RAYPATH=.:$OFFICE/../lib
C=3934284226
FILES=$(cat office.files)
VIEW="-vp 0 36 -25 -vd -0.357771 -0.268328 0.894427 -vu 0 1 0 -vh 45 -vv 45"
t() { local name=$1; shift; /usr/bin/time -f "$name: %e s wall, %M KB peak RSS" "$@" 2>"$OUT/$name.log" || { cat "$OUT/$name.log"; exit 1; }; tail -1 "$OUT/$name.log"; }
t mkpmap-shard "$SL" --threads 2 mkpmap -apt "$OUT/s.tpm" 10m $C $FILES --shard 0/10 -fo+ -v
for k in 0 1 2 3; do t "mkpmap-4shard-$k" "$SL" --threads 2 mkpmap -apt "$OUT/m.tpm" 2m $C $FILES --shard $k/4 -fo+ -v; done
t merge-maps "$SL" --threads 2 merge-maps "$OUT"/m.tpm.shard-*-of-4
ls -l "$OUT/m.tpm" | awk '{print "map bytes: " $5}'
for k in 0 1 2 3; do t "cube-shard-$k" "$SL" --threads 2 render "$OUT/m.tpm" $FILES $VIEW -x 192 -y 108 --times 0..100ns:1000 -o "$OUT/cube.npy" --shard $k/4; done
ls -l "$OUT"/cube.npy.shard-* | awk '{s+=$5} END {print "partial bytes: " s}'
t merge "$SL" --threads 2 merge "$OUT"/cube.npy.shard-*-of-4
ls -l "$OUT/cube.npy" | awk '{print "cube bytes: " $5}'
