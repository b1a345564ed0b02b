#!/bin/sh
# Records Radiance's noise3, noise3x/y/z and fnoise3 through rtrace (they
# exist only in the renderer): a glow polygon at z = 0 modified by a
# brightfunc "2 + f(x, y, z)", hit by rays straight down at the points of
# points.txt; rtrace prints the glow's radiance = 2 + f (float precision).
# Usage: scripts/record_noise3_rtrace.sh > tests/data/cal/noise3_rtrace.txt
set -e
PYRAD=/root/.pyenv/versions/3.11.7/lib/python3.11/site-packages/pyradiance
export PATH=$PYRAD/bin:$PATH RAYPATH=.:$PYRAD/lib
d=$(mktemp -d); trap 'rm -rf "$d"' EXIT; cd "$d"
# points (x, y): the noise is taken at (x*1.37, y*0.91 + 0.2, 0.37*x - 1.1)
python3 -c "
import random; r = random.Random(3)
for i in range(40): print('%.6f %.6f 1  0 0 -1' % (r.uniform(-9, 9), r.uniform(-9, 9)))" > rays.txt
echo "# Radiance 6.0a rtrace -h -ov: radiance 2 + F(X, Y, Z) with X = Px*1.37, Y = Py*0.91+0.2, Z = 0.37*Px-1.1;"
echo "# written by scripts/record_noise3_rtrace.sh. Columns: Px Py, then F for each function below."
printf '# noise3 noise3x noise3y noise3z fnoise3 noise3x_after_noise3\n'
for f in "noise3(X,Y,Z)" "noise3x(X,Y,Z)" "noise3y(X,Y,Z)" "noise3z(X,Y,Z)" "fnoise3(X,Y,Z)" "noise3x(X,Y,Z) + 0*noise3(X,Y,Z)"; do
  cat > nz.cal <<CAL
X = Px*1.37; Y = Py*0.91 + 0.2; Z = 0.37*Px - 1.1;
nzf = 2 + 0*noise3(X,Y,Z) + $f;
CAL
  cat > s.rad <<RAD
void brightfunc nz
2 nzf nz.cal
0
0
nz glow g
0 0 4 1 1 1 0
g polygon p
0 0 12 -100 -100 0  100 -100 0  100 100 0  -100 100 0
RAD
  oconv s.rad > s.oct
  rtrace -h -ov -ab 0 s.oct < rays.txt | awk '{print $1}' > "col$(ls col* 2>/dev/null | wc -l)"
done
awk '{print $1, $2}' rays.txt | paste -d' ' - col0 col1 col2 col3 col4 col5
