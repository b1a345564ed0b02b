#!/usr/bin/env bash
# Per-shard and per-pass costs behind the scale-on-paper estimate in
# docs/scale.md, on the office (radiance-tests/office): mkpmap shards and
# merge-maps, a 10M-photon pass map, a 384x216x1000-bin cube as 2 passes x
# 2 row shards (pass 1 traced in memory by --pass-of) and their merge, each
# under /usr/bin/time (wall s, peak RSS KB). Not part of the test suite.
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
# model.vp's eye and direction, 16:9 (tan 30° : tan 18° = 16 : 9).
VIEW="-vp 0 36 -25 -vd -0.357771 -0.268328 0.894427 -vu 0 1 0 -vh 60 -vv 36"
t() { local name=$1; shift; /usr/bin/time -f "$name: %e s wall, %M KB peak RSS" "$@" 2>"$OUT/$name.log" || { cat "$OUT/$name.log"; exit 1; }; grep timings "$OUT/$name.log" || true; tail -1 "$OUT/$name.log"; }
echo "load: $(uptime)"
t mkpmap-shard "$SL" --threads 2 mkpmap -apt "$OUT/s.tpm" 10m $C $FILES --shard 0/10 -fo+ -v
for k in 0 1 2 3; do t "mkpmap-4shard-$k" "$SL" --threads 2 mkpmap -apt "$OUT/m.tpm" 2m $C $FILES --shard $k/4 -fo+ -v; done
t merge-maps "$SL" --threads 2 merge-maps --force "$OUT"/m.tpm.shard-*-of-4
t mkpmap-pass0 "$SL" --threads 2 mkpmap -apt "$OUT/p0.tpm" 10m $C $FILES -fo+ -v
ls -l "$OUT/p0.tpm" | awk '{print "pass map bytes: " $5}'
for s in 0 1; do
  t "cube-pass0-shard$s" "$SL" --threads 2 render "$OUT/p0.tpm" $FILES $VIEW -x 384 -y 216 --times 0..100ns:1000 -o "$OUT/cube.npy" --pass-of 0/2 --shard $s/2
  t "cube-pass1-shard$s" "$SL" --threads 2 render "$OUT/p0.tpm" $FILES $VIEW -x 384 -y 216 --times 0..100ns:1000 -o "$OUT/cube.npy" --pass-of 1/2 --shard $s/2
done
ls -l "$OUT"/cube.npy.pass-* | awk '{s+=$5} END {print "partial bytes: " s}'
t merge "$SL" --threads 2 merge "$OUT"/cube.npy.pass-*
ls -l "$OUT/cube.npy" | awk '{print "cube bytes: " $5}'
echo "load: $(uptime)"
