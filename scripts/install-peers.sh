#!/usr/bin/env bash
# Install the libraries bench/peers compares normalkit with, and only those missing.
#
# Everything comes from Debian 12 packages (plus three.js from npm, installed by
# scripts/bench-peers.sh into the build folder, so nothing global is touched for it).
# Safe to run again: a package already installed is skipped, and apt is not even asked.
set -euo pipefail

packages=(
  libopenmesh-dev   # OpenMesh 9
  libcgal-dev       # CGAL 5.5 (header-only; pulls GMP/MPFR)
  libopen3d-dev     # Open3D 0.16 (C++ API)
  libassimp-dev     # assimp 5.2
  libeigen3-dev     # CGAL's and Open3D's CMake packages look for it; the libigl-style peer is written in it
  nodejs npm        # three.js runs under node
  time              # /usr/bin/time -v for the file-to-file peak memory
  libbenchmark-dev libtbb-dev
)

missing=()
for p in "${packages[@]}"; do
  # node from another source (nodesource) also counts: a working `node` and `npm` is enough.
  if [[ $p == nodejs ]] && command -v node >/dev/null; then continue; fi
  if [[ $p == npm ]] && command -v npm >/dev/null; then continue; fi
  if dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q '^install ok installed'; then continue; fi
  missing+=("$p")
done

if ((${#missing[@]} == 0)); then
  echo "install-peers: everything is already installed"
  exit 0
fi

echo "install-peers: installing ${missing[*]}"
SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO=sudo; fi
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
