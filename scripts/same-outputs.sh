#!/usr/bin/env bash
# Checks that two slowlight binaries write the same bytes: a photon map, a
# 512² rpict frame (steady and at 5 ns, and 256² at 1.2 ns), a PLY point cloud, the demo's HDR frames, a cube .npy,
# a probe CSV and an rtrace run, all at the default seed. Used to show that
# a refactor changes no output (not part of the test suite; takes ~2 min).
#
#   scripts/same-outputs.sh OLD_BINARY NEW_BINARY
#
# Build the old one from a commit with e.g.
#   git worktree add /tmp/old <commit> && cargo build --release --manifest-path /tmp/old/Cargo.toml
set -euo pipefail
old=$(realpath "$1"); new=$(realpath "$2")
root=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
scene="$root/examples/cornell/cornell.rad"
vf="$root/examples/cornell/cornell.vf"
printf '450 0.5 100 0 1 0 floor\n100 200 500 1 0 0 wall\n' > "$work/points.txt"

run() { # run NAME BINARY: writes every output into $work/NAME
  local d="$work/$1"
  mkdir -p "$d"; cd "$d"
  # Maps record their command line: give both binaries the same argv[0].
  b() { (exec -a slowlight "$bin" "$@"); }
  bin="$2"
  b mkpmap -apt map.tpm 200k 2.99792458e11 "$scene" >/dev/null 2>&1
  b rpict -ap map.tpm 100 -vf "$vf" -x 512 -y 512 "$scene" > steady.hdr 2>/dev/null
  b rpict -ap map.tpm 100 5e-9 -vf "$vf" -x 512 -y 512 "$scene" > t5ns.hdr 2>/dev/null
  b render map.tpm "$scene" -vf "$vf" -x 64 -y 64 --times 0..10ns:50 -o cube.npy >/dev/null 2>&1
  b probe map.tpm "$scene" --points "$work/points.txt" --times 0..20ns:200 -o probe.csv >/dev/null 2>&1
  b points map.tpm -o points.ply >/dev/null 2>&1
  b rpict -ap map.tpm 100 1.2e-9 -vf "$vf" -x 256 -y 256 "$scene" > t1.2ns.hdr 2>/dev/null
  b rtrace -h -I -ap map.tpm 200 "$scene" < "$work/points.txt" > rtrace.txt 2>/dev/null
  b demo -o demo --photons 200k --size 128 >/dev/null 2>&1
  rm -f demo/*.png # labelled pictures may change; their numbers are in the .hdr files
  # Headers name the software version and the command; compare the pixels.
  for f in steady.hdr t5ns.hdr t1.2ns.hdr demo/*.hdr; do
    python3 - "$f" <<'EOF'
import sys
p = sys.argv[1]
b = open(p, 'rb').read()
i = b.index(b'\n\n')          # end of the text header
j = b.index(b'\n', i + 2)     # the resolution line
open(p + '.pixels', 'wb').write(b[j + 1:])
EOF
  done
}
run old "$old"
run new "$new"
status=0
cd "$work/old"
for f in $(find . -type f ! -name '*.hdr' | sort); do
  if cmp -s "$f" "$work/new/$f"; then echo "same      $f"; else echo "DIFFERENT $f"; status=1; fi
done
exit $status
