#!/bin/sh
# Radiance 6.0a (pyradiance 1.3.1) references for src/shading/tests.rs
# (function_materials_match_rtrace): make_reference.sh's set-up (a patch at z = 0
# lit by a distant source of 0.1°, -ab 0, geometries.txt) with plasfunc and metfunc
# (funcbrdf.cal's Phong function).
# Output: rtrace_func.txt.  Run from this folder: sh make_reference_func.sh
set -e
mats=$(mktemp)
trap 'rm -f "$mats"' EXIT
cat > "$mats" <<'EOM'
plasfunc void plasfunc m 2 phong funcbrdf.cal 0 5 .6 .4 .2 .3 20
metfunc void metfunc m 2 phong funcbrdf.cal 0 5 .9 .7 .5 .6 8
EOM
sh make_reference.sh geometries.txt rtrace_func.txt "$mats"
