#!/bin/sh
# Radiance 6.0a (pyradiance 1.3.1) references for src/shading/tests.rs
# (brtdfunc_matches_rtrace): the radiance off a large patch of BRTDfunc at
# z = 0, lit by one distant source of 0.1° (radiance 4e5) and a uniform glow
# environment of radiance 1 (which the mirror and transmitted rays see),
# from above and below, with no indirect light (-ab 0, -av 0).
# Each line of geometries_brtd.txt: source θ φ, view θ φ (degrees from +z,
# from +x). Output: rtrace_brtd.txt: material, the four angles, RGB radiance.
# Run from this folder: sh make_reference_brtd.sh
set -e
PR=$(python3 -c "import pyradiance,os;print(os.path.dirname(pyradiance.__file__))")
RB=$PR/bin
export RAYPATH=.:$PR/lib
: > rtrace_brtd.txt
while read -r name mat; do
  while read -r ts ps to po; do
    [ -z "$ts" ] && continue
    sx=$(python3 -c "import math;t,p=math.radians($ts),math.radians($ps);print(math.sin(t)*math.cos(p),math.sin(t)*math.sin(p),math.cos(t))")
    ray=$(python3 -c "import math;t,p=math.radians($to),math.radians($po);d=(math.sin(t)*math.cos(p),math.sin(t)*math.sin(p),math.cos(t));print(*[5*x for x in d],*[-x for x in d])")
    cat > /tmp/brtdref.rad <<EOR
void light sun_mat 0 0 3 4e5 4e5 4e5
sun_mat source sun 0 0 4 $sx 0.1
void glow env_mat 0 0 4 1 1 1 0
env_mat source env 0 0 4 0 0 1 360
$mat
m polygon patch 0 0 12 -10 -10 0 10 -10 0 10 10 0 -10 10 0
EOR
    "$RB/oconv" /tmp/brtdref.rad > /tmp/brtdref.oct
    v=$(echo "$ray" | "$RB/rtrace" -h -ab 0 -av 0 0 0 -dj 0 -ds 0 -dt 0 -dc 1 -dr 0 -lr 6 -lw 1e-5 -ov /tmp/brtdref.oct)
    echo "$name $ts $ps $to $po $v" >> rtrace_brtd.txt
  done < geometries_brtd.txt
done <<'EOM'
brtd_dd void BRTDfunc m 10 mr mr mr mt mt mt ddr ddg ddb brtd.cal 0 10 .3 .2 .1 .05 .1 .15 .1 .1 .1 20
brtd_plain void BRTDfunc m 10 .1 .1 .1 .2 .2 .2 0 0 0 . 0 9 .5 .4 .3 .2 .2 .2 .05 .1 .15
EOM
