#!/bin/sh
# Radiance 6.0a (pyradiance 1.3.1) references for src/shading/tests.rs
# (data_materials_match_rtrace): make_reference.sh's set-up (a patch at z = 0
# lit by a distant source of 0.1°, -ab 0, geometries.txt) with the *data materials
# (lobe.dat through brdfdata.cal).
# Output: rtrace_data.txt.  Run from this folder: sh make_reference_data.sh
set -e
mats=$(mktemp)
trap 'rm -f "$mats"' EXIT
cat > "$mats" <<'EOM'
plasdata void plasdata m 4 scaled lobe.dat brdfdata.cal cosl 0 5 .6 .4 .2 .3 2
metdata void metdata m 4 noop lobe.dat brdfdata.cal cosl 0 4 .9 .7 .5 .6
transdata void transdata m 4 scaled lobe.dat brdfdata.cal cosl 0 7 .6 .5 .4 .2 .6 .5 1.5
EOM
sh make_reference.sh geometries.txt rtrace_data.txt "$mats"
