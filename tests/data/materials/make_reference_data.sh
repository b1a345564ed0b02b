#!/bin/sh
# Radiance 6.0a (pyradiance 1.3.1) references for src/shading/tests.rs
# (data_materials_match_rtrace): the radiance off a large patch of
# each *data material at z = 0 (lobe.dat through brdfdata.cal), lit by one distant source of 0.1°, seen from known
# directions, with no indirect light (-ab 0, -av 0) and no specular rays
# traced (-st 1: the highlight comes from the direct calculation only).
# Each line of geometries.txt: source θ φ, view θ φ (degrees from +z, from +x).
# Output: rtrace_data.txt, one line per material and geometry: material, the four
# angles, then the RGB radiance.  Run from this folder: sh make_reference_data.sh
set -e
PR=$(python3 -c "import pyradiance,os;print(os.path.dirname(pyradiance.__file__))")
RB=$PR/bin
export RAYPATH=.:$PR/lib
: > rtrace_data.txt
while read -r name mat; do
  while read -r ts ps to po; do
    [ -z "$ts" ] && continue
    sx=$(python3 -c "import math;t,p=math.radians($ts),math.radians($ps);print(math.sin(t)*math.cos(p),math.sin(t)*math.sin(p),math.cos(t))")
    ray=$(python3 -c "import math;t,p=math.radians($to),math.radians($po);d=(math.sin(t)*math.cos(p),math.sin(t)*math.sin(p),math.cos(t));print(*[5*x for x in d],*[-x for x in d])")
    cat > /tmp/dataref.rad <<EOR
void light sun_mat 0 0 3 4e5 4e5 4e5
sun_mat source sun 0 0 4 $sx 0.1
$mat
m polygon patch 0 0 12 -10 -10 0 10 -10 0 10 10 0 -10 10 0
EOR
    "$RB/oconv" /tmp/dataref.rad > /tmp/dataref.oct
    v=$(echo "$ray" | "$RB/rtrace" -h -ab 0 -av 0 0 0 -st 1 -dj 0 -ds 0 -dt 0 -dc 1 -dr 0 -lw 0 -ov /tmp/dataref.oct)
    echo "$name $ts $ps $to $po $v" >> rtrace_data.txt
  done < geometries.txt
done <<'EOM'
plasdata void plasdata m 4 scaled lobe.dat brdfdata.cal cosl 0 5 .6 .4 .2 .3 2
metdata void metdata m 4 noop lobe.dat brdfdata.cal cosl 0 4 .9 .7 .5 .6
transdata void transdata m 4 scaled lobe.dat brdfdata.cal cosl 0 7 .6 .5 .4 .2 .6 .5 1.5
EOM
