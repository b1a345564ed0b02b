#!/usr/bin/env bash
# Cross-checks slowlight against Radiance's own tools (tests/outputs.rs):
# getinfo/pvalue read our RGBE pictures, we read pvalue's, vwrays gives the
# same eye rays and resolutions as our camera and views.
# Radiance comes from PyPI (pyradiance ships its binaries); set RADIANCE_BIN
# to use another installation's bin directory instead.
set -euo pipefail
cd "$(dirname "$0")/.."

if [[ -z "${RADIANCE_BIN:-}" ]]; then
    PY=${PYTHON:-python3}
    if ! "$PY" -c 'import pyradiance' 2>/dev/null; then
        "$PY" -m pip install --quiet 'pyradiance==1.3.1'
    fi
    RADIANCE_BIN="$("$PY" -c 'import os, pyradiance; print(os.path.join(os.path.dirname(pyradiance.__file__), "bin"))')"
fi
for t in getinfo pvalue vwrays; do
    [[ -x "$RADIANCE_BIN/$t" ]] || { echo "no $t in $RADIANCE_BIN" >&2; exit 1; }
done
export RADIANCE_BIN
echo "using Radiance tools from $RADIANCE_BIN"
cargo test --release --test outputs -- --ignored
