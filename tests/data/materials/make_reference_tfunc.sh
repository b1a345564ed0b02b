#!/bin/sh
# Radiance 6.0a (pyradiance 1.3.1) references for src/shading/tests.rs
# (transfunc_matches_rtrace): the radiance off a large patch of
# transfunc with aniso.cal (Radiance's test/renders/aniso.cal) from
# either side, with its up vector off the normal; the second material is
# the corpus's tfunc window (its up vector turned to +y: +z is this
# patch's normal),  at z = 0, lit by one distant source of 0.1°, seen from known
# directions, with no indirect light (-ab 0, -av 0) and no specular rays
# traced (-st 1: the highlight comes from the direct calculation only).
# Each line of geometries_tfunc.txt: source θ φ, view θ φ (degrees from +z, from +x).
# Output: rtrace_tfunc.txt, one line per material and geometry: material, the four
# angles, then the RGB radiance.  Run from this folder: sh make_reference.sh
set -e
PR=$(python3 -c "import pyradiance,os;print(os.path.dirname(pyradiance.__file__))")
RB=$PR/bin
export RAYPATH=.:$PR/lib
: > rtrace_tfunc.txt
while read -r name mat; do
  while read -r ts ps to po; do
    [ -z "$ts" ] && continue
    sx=$(python3 -c "import math;t,p=math.radians($ts),math.radians($ps);print(math.sin(t)*math.cos(p),math.sin(t)*math.sin(p),math.cos(t))")
    ray=$(python3 -c "import math;t,p=math.radians($to),math.radians($po);d=(math.sin(t)*math.cos(p),math.sin(t)*math.sin(p),math.cos(t));print(*[5*x for x in d],*[-x for x in d])")
    cat > /tmp/matref.rad <<EOR
void light sun_mat 0 0 3 4e5 4e5 4e5
sun_mat source sun 0 0 4 $sx 0.1
$mat
m polygon patch 0 0 12 -10 -10 0 10 -10 0 10 10 0 -10 10 0
EOR
    "$RB/oconv" /tmp/matref.rad > /tmp/matref.oct
    v=$(echo "$ray" | "$RB/rtrace" -h -ab 0 -av 0 0 0 -st 1 -dj 0 -ds 0 -dt 0 -dc 1 -dr 0 -lw 0 -ov /tmp/matref.oct)
    echo "$name $ts $ps $to $po $v" >> rtrace_tfunc.txt
  done < geometries_tfunc.txt
done <<'EOM'
tfunc void transfunc m 2 absdf aniso.cal 0 11 .9 .7 .5 .05 .8 .9 .3 .1 1 1 0
tfunc_corpus void transfunc m 2 absdf aniso.cal 0 11 .9 .9 .9 .05 .8 .9 .1 .02 0 1 0
EOM
