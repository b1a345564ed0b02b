#!/bin/sh
# Radiance 6.0a (pyradiance 1.3.1) references for src/shading/tests.rs
# (anisotropic_materials_match_rtrace): the radiance off a large patch of
# each material at z = 0, lit by one distant source of 0.1°, seen from known
# directions, with no indirect light (-ab 0, -av 0) and no specular rays
# traced (-st 1: the highlight comes from the direct calculation only).
# Each line of geometries.txt: source θ φ, view θ φ (degrees from +z, from +x).
# Output: rtrace.txt, one line per material and geometry: material, the four
# angles, then the RGB radiance.  Run from this folder: sh make_reference.sh
# Other tables of the same set-up: sh make_reference.sh GEOMETRIES OUTPUT MATERIALS
# (MATERIALS: lines of "name material", as below; see make_reference_tfunc.sh).
set -e
GEOM=${1:-geometries.txt}
OUT=${2:-rtrace.txt}
MATS=${3:-}
PR=$(python3 -c "import pyradiance,os;print(os.path.dirname(pyradiance.__file__))")
RB=$PR/bin
export RAYPATH=.:$PR/lib
materials() {
  if [ -n "$MATS" ]; then cat "$MATS"; return; fi
  cat <<'EOM'
plastic2 void plastic2 m 4 1 0 0 . 0 6 .6 .4 .2 .08 .1 .25
metal2 void metal2 m 4 0 1 0 . 0 6 .9 .7 .5 .8 .15 .06
trans2 void trans2 m 4 1 1 0 . 0 8 .6 .5 .4 .05 .1 .2 .5 0
ashik2 void ashik2 m 4 1 1 0 . 0 8 .3 .1 .05 .2 .2 .3 20 80
EOM
}
: > "$OUT"
materials | while read -r name mat; do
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
    echo "$name $ts $ps $to $po $v" >> "$OUT"
  done < "$GEOM"
done
