#!/usr/bin/env bash
# Installs the Debian packages slowlight can use. None is needed to build
# or test the default (pure Rust) crate; these enable optional features:
#   ffmpeg          -> `-o anim.mp4` video output
#   libembree-dev   -> `--features embree` (Intel Embree 3 ray tracing)
# Idempotent: skips packages that are already installed. Needs root or sudo.
set -euo pipefail
want=()
for pkg in "$@"; do
  dpkg -s "$pkg" >/dev/null 2>&1 || want+=("$pkg")
done
[ ${#want[@]} -eq 0 ] && exit 0
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${want[@]}" >/dev/null
