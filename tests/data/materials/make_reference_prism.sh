#!/bin/sh
# Radiance 6.0a (pyradiance 1.3.1) references for src/shading/tests.rs
# (prisms_match_rtrace): the radiance through a large patch of prism1 or
# prism2 at z = 0 (prism.cal from Radiance's test suite, its frame turned by -rx 90), lit only by a glow environment whose radiance
# 10 + Dx + 2 Dy + 3 Dz (prismenv.cal) tells the redirected directions
# apart, with no indirect light (-ab 0, -av 0).
# Each line of geometries_prism.txt: view θ φ (degrees from +z, from +x).
# Output: rtrace_prism.txt: material, the two angles, RGB radiance.
# Run from this folder: sh make_reference_prism.sh
set -e
PR=$(python3 -c "import pyradiance,os;print(os.path.dirname(pyradiance.__file__))")
RB=$PR/bin
export RAYPATH=.:$PR/lib
: > rtrace_prism.txt
while read -r name mat; do
  while read -r to po; do
    [ -z "$to" ] && continue
    ray=$(python3 -c "import math;t,p=math.radians($to),math.radians($po);d=(math.sin(t)*math.cos(p),math.sin(t)*math.sin(p),math.cos(t));print(*[5*x for x in d],*[-x for x in d])")
    cat > /tmp/prismref.rad <<EOR
void brightfunc envpat 2 envb prismenv.cal 0 0
envpat glow env_mat 0 0 4 1 1 1 0
env_mat source env 0 0 4 0 0 1 360
$mat
m polygon patch 0 0 12 -10 -10 0 10 -10 0 10 10 0 -10 10 0
EOR
    "$RB/oconv" /tmp/prismref.rad > /tmp/prismref.oct
    v=$(echo "$ray" | "$RB/rtrace" -h -ab 0 -av 0 0 0 -dj 0 -ds 0 -dt 0 -dc 1 -dr 0 -lr 6 -lw 1e-5 -ov /tmp/prismref.oct)
    echo "$name $to $po $v" >> rtrace_prism.txt
  done < geometries_prism.txt
done <<'EOM'
prism1 void prism1 m 7 coef1 dx1 dy1 dz1 prism.cal -rx 90 0 4 1.52 .2 .1 .2
prism2 void prism2 m 11 coef1 dx1 dy1 dz1 coef2 dx2 dy2 dz2 prism.cal -rx 90 0 4 1.52 .2 .1 .2
simple void prism2 m 9 .6 Dx Dy -Dz .3 -Dy Dx Dz . 0 0
EOM
