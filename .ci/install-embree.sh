#!/usr/bin/env bash
# Installs Intel Embree 3 (Debian's libembree-dev) for `cargo build --features embree`.
# Idempotent and quiet: does nothing when the library is already installed.
set -euo pipefail
if dpkg-query -W -f='${Status}' libembree-dev 2>/dev/null | grep -q "install ok installed"; then
    exit 0
fi
export DEBIAN_FRONTEND=noninteractive
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
$SUDO apt-get update -qq >/dev/null
$SUDO apt-get install -y -qq --no-install-recommends libembree-dev >/dev/null
