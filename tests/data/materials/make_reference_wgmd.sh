#!/bin/sh
# Radiance 6.0a (pyradiance 1.3.1) references for src/shading/tests.rs
# (wgmdfunc_matches_rtrace): the radiance off a large patch of WGMDfunc at
# z = 0, lit by one distant source of 0.1° (radiance 4e5) and a uniform glow
# environment of radiance 1 (which the mirror and transmitted rays see),
# from above and below, with no indirect light (-ab 0, -av 0) and no rough specular rays
# (-st 1: the rough lobes come from the direct calculation only).
# Each line of geometries_brtd.txt: source θ φ, view θ φ (degrees from +z,
# from +x). Output: rtrace_wgmd.txt: material, the four angles, RGB radiance.
# Run from this folder: sh make_reference_wgmd.sh
set -e
PR=$(python3 -c "import pyradiance,os;print(os.path.dirname(pyradiance.__file__))")
RB=$PR/bin
export RAYPATH=.:$PR/lib
: > rtrace_wgmd.txt
while read -r name mat; do
  while read -r ts ps to po; do
    [ -z "$ts" ] && continue
    sx=$(python3 -c "import math;t,p=math.radians($ts),math.radians($ps);print(math.sin(t)*math.cos(p),math.sin(t)*math.sin(p),math.cos(t))")
    ray=$(python3 -c "import math;t,p=math.radians($to),math.radians($po);d=(math.sin(t)*math.cos(p),math.sin(t)*math.sin(p),math.cos(t));print(*[5*x for x in d],*[-x for x in d])")
    cat > /tmp/wgmdref.rad <<EOR
void light sun_mat 0 0 3 4e5 4e5 4e5
sun_mat source sun 0 0 4 $sx 0.1
void glow env_mat 0 0 4 1 1 1 0
env_mat source env 0 0 4 0 0 1 360
$mat
m polygon patch 0 0 12 -10 -10 0 10 -10 0 10 10 0 -10 10 0
EOR
    "$RB/oconv" /tmp/wgmdref.rad > /tmp/wgmdref.oct
    v=$(echo "$ray" | "$RB/rtrace" -h -ab 0 -av 0 0 0 -dj 0 -ds 0 -dt 0 -dc 1 -dr 0 -st 1 -lr 6 -lw 1e-5 -ov /tmp/wgmdref.oct)
    echo "$name $ts $ps $to $po $v" >> rtrace_wgmd.txt
  done < geometries_brtd.txt
done <<'EOM'
wgmd_rough void WGMDfunc m 13 void .08 .1 .2 void 0 0 0 void 1 0 0 . 0 9 .5 .4 .3 .2 .2 .2 .1 .1 .1
wgmd_mirror void WGMDfunc m 13 void .05 0 0 void .3 0 0 void 1 0 0 . 0 9 .3 .2 .1 .1 .1 .1 .2 .2 .2
wgmd_pattern void colorfunc cf 4 .8 .6 .4 . 0 0 cf WGMDfunc m 13 inherit .1 .15 .15 void 0 0 0 cf 0 1 0 . 0 9 .5 .5 .5 .3 .3 .3 .2 .2 .2
EOM

