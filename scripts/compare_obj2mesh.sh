#!/bin/sh
# Radiance's rtrace on the .rtm slowlight's obj2mesh writes against the one
# Radiance's obj2mesh writes, from the same .obj: first-hit distances (-oL)
# of 5000 random rays near the cab model must agree to 1e-3 relative.
# Needs Radiance (obj2mesh, oconv, rtrace) on PATH and RAYPATH set to its lib.
# Result on 2026-12-16 (Radiance 6.0a via pyradiance 1.3.1):
#   rays 5000 hits 1154 mismatches 0
set -e
obj=${1:-tests/data/mesh/cab.obj}
dir=$(mktemp -d)
target/release/slowlight obj2mesh "$obj" "$dir/ours.rtm"
obj2mesh "$obj" "$dir/theirs.rtm"
cd "$dir"
for m in ours theirs; do
    printf 'void plastic grey 0 0 5 .5 .5 .5 0 0\ngrey mesh cab 1 %s.rtm\n0\n0\n' $m > $m.rad
    oconv $m.rad > $m.oct
done
python3 -c "
import random
random.seed(1)
for i in range(5000):
    print(12+random.uniform(-3,3), 5+random.uniform(-2,2), 16+random.uniform(-1,1), random.uniform(-1,1), random.uniform(-1,1), random.uniform(-1,1))
" > rays.txt
for m in ours theirs; do rtrace -h -ab 0 -oL $m.oct < rays.txt > $m.out; done
paste ours.out theirs.out | awk '{if ($2<1e10 && $2>0) hit++; d=$1-$2; if (d<0)d=-d; if (d>1e-3*($2>1?$2:1)) bad++} END {print "rays", NR, "hits", hit, "mismatches", bad+0}'
