#!/bin/sh
# Radiance 6.0a (pyradiance 1.3.1) references for src/shading/tests.rs
# (transfunc_matches_rtrace): make_reference.sh's set-up with transfunc and
# aniso.cal (Radiance's test/renders/aniso.cal), seen from either side, with
# its up vector off the normal; the second material is the corpus's tfunc
# window (its up vector turned to +y: +z is this patch's normal).
# Each line of geometries_tfunc.txt: source θ φ, view θ φ. Output:
# rtrace_tfunc.txt.  Run from this folder: sh make_reference_tfunc.sh
set -e
mats=$(mktemp)
trap 'rm -f "$mats"' EXIT
cat > "$mats" <<'EOM'
tfunc void transfunc m 2 absdf aniso.cal 0 11 .9 .7 .5 .05 .8 .9 .3 .1 1 1 0
tfunc_corpus void transfunc m 2 absdf aniso.cal 0 11 .9 .9 .9 .05 .8 .9 .1 .02 0 1 0
EOM
sh make_reference.sh geometries_tfunc.txt rtrace_tfunc.txt "$mats"
