#!/usr/bin/env bash
# Speed of slowlight against Radiance 6 on the built-in Cornell box, each
# baseline measured in the same run (docs/benchmarks.md explains the figures):
#   bench mkpmap: slowlight's map pipeline vs oconv + mkpmap -apg (stored photons/s)
#   bench render: a 512x512 N=50 steady frame, slowlight rpict vs rpict -ab -1 -ap
# Radiance comes from PyPI (pyradiance ships its binaries); set RADIANCE_BIN
# to use another installation's bin folder. JSON results go to $OUT
# (default bench-results/). Extra arguments go to both bench commands,
# e.g. `--photons 1m` or `--threads 1`.
set -euo pipefail
cd "$(dirname "$0")/.."

if [[ -z "${RADIANCE_BIN:-}" ]]; then
    PY=${PYTHON:-python3}
    if ! "$PY" -c 'import pyradiance' 2>/dev/null; then
        "$PY" -m pip install --quiet 'pyradiance==1.3.1'
    fi
    RADIANCE_BIN="$("$PY" -c 'import os, pyradiance; print(os.path.join(os.path.dirname(pyradiance.__file__), "bin"))')"
fi
for t in oconv mkpmap rpict; do
    [[ -x "$RADIANCE_BIN/$t" ]] || { echo "no $t in $RADIANCE_BIN" >&2; exit 1; }
done
echo "using Radiance tools from $RADIANCE_BIN"

cargo build --release --quiet
OUT=${OUT:-bench-results}
mkdir -p "$OUT"
stamp=$(date -u +%Y%m%dT%H%M%SZ)
target/release/slowlight bench mkpmap --radiance "$RADIANCE_BIN" --json "$OUT/mkpmap-$stamp.json" "$@"
target/release/slowlight bench render --radiance "$RADIANCE_BIN" --json "$OUT/render-$stamp.json" "$@"
