#!/usr/bin/env bash
# Rays per second on an instanced scene and on a 1M-triangle mesh, slowlight
# against Radiance's rtrace over the same rays, in the same run; and the peak
# memory of 1000 instances of that mesh.
#
# usage: scripts/bench_rays_vs_radiance.sh [RENDERS_DIR] [RAYS]
#   RENDERS_DIR: Radiance's test/renders folder (porsches.rad, porsche.octf);
#                without it only the mesh is timed.
#   RAYS:        rays per measurement (default 1m).
# Needs Radiance (pip install pyradiance==1.3.1) for obj2mesh and rtrace.
# Not part of the test suite: it takes a few minutes.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
sl=${SLOWLIGHT:-$here/target/release/slowlight}
renders=${1:-}
rays=${2:-1m}
rad=$(python3 -c "import pyradiance,os;print(os.path.dirname(pyradiance.__file__))")/bin
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
# A wavy sheet of 500 x 1000 quads, 1 000 000 triangles, 10 x 20 m.
python3 - <<'PY'
import math
nx, ny = 500, 1000
with open("wavy.obj", "w") as f:
    for j in range(ny + 1):
        for i in range(nx + 1):
            x, y = 10.0 * i / nx, 20.0 * j / ny
            f.write(f"v {x:.5f} {y:.5f} {0.3 * math.sin(3 * x) * math.cos(2 * y):.5f}\n")
    for j in range(ny):
        for i in range(nx):
            a = j * (nx + 1) + i + 1
            f.write(f"f {a} {a + 1} {a + nx + 2}\nf {a} {a + nx + 2} {a + nx + 1}\n")
PY
"$rad/obj2mesh" wavy.obj wavy.rtm
cat > mesh.rad <<'RAD'
void plastic grey 0 0 5 .5 .5 .5 0 0
grey mesh wavy 1 wavy.rtm 0 0
RAD
# 1000 instances of it on a 40 x 25 grid.
python3 -c "
print('void plastic grey 0 0 5 .5 .5 .5 0 0')
for k in range(1000):
    print(f'grey mesh w{k} 5 wavy.rtm -t {12 * (k % 40)} {22 * (k // 40)} 0 0 0')
" > inst1000.rad
scenes=(--scene "$work/mesh.rad")
if [ -n "$renders" ]; then
  scenes+=(--scene "$(cd "$renders" && pwd)/porsches.rad")
fi
"$sl" bench rays --rays "$rays" --repeat 2 --radiance "$rad" "${scenes[@]}" --json "$work/rays.json"
echo "== memory: 1000 instances of the 1M-triangle mesh (100k rays, slowlight only)"
/usr/bin/time -f "peak RSS %M kB, %e s" "$sl" bench rays --rays 100k --repeat 1 --no-radiance --scene "$work/inst1000.rad" 2>&1 | tail -2
/usr/bin/time -f "one instance: peak RSS %M kB, %e s" "$sl" bench rays --rays 100k --repeat 1 --no-radiance --scene "$work/mesh.rad" 2>&1 | tail -1
