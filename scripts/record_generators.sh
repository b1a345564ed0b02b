#!/usr/bin/env bash
# Records Radiance's generator outputs for the native generators' tests:
# runs each `id: command` of tests/data/generators/commands.txt (and of
# tests/data/generators/xform/commands.txt) with Radiance's own programs and
# writes its standard output to id.rad beside it. Then `cargo test --release
# --lib scene::generators` and `--test generators` compare against them.
#
# Usage: scripts/record_generators.sh [RADIANCE_BIN]
#   RADIANCE_BIN  folder with genbox, genprism, ..., xform (default:
#                 pyradiance's binaries).
set -euo pipefail
BIN=${1:-/root/.pyenv/versions/3.11.7/lib/python3.11/site-packages/pyradiance/bin}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
export PATH="$BIN:$PATH"
export RAYPATH=.
for dir in "$ROOT/tests/data/generators" "$ROOT/tests/data/generators/xform"; do
  [ -f "$dir/commands.txt" ] || continue
  cd "$dir"
  n=0
  while IFS= read -r line; do
    case "$line" in ''|'#'*) continue ;; esac
    id=${line%%: *}
    cmd=${line#*: }
    eval "$cmd" > "$id.rad"
    n=$((n + 1))
  done < commands.txt
  echo "$dir: recorded $n commands"
done
