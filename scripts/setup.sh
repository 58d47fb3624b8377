#!/usr/bin/env bash
# Set-up on Debian 12 (as root): installs the packages that are missing, fetches the demo input,
# configures and builds normalkit in build/.  usage: scripts/setup.sh [--tests]
#   --tests   also the test tools (GoogleTest, clang-14 + its sanitizer runtime for the fuzz targets,
#             clang-format-14 and clang-tidy-14 for scripts/lint.sh)
# Environment: NK_BUILD_DIR (default build), NK_CMAKE_FLAGS (extra configure flags).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${NK_BUILD_DIR:-build}

packages=(cmake make g++ pkg-config libcgal-demo
          libtbb-dev libcli11-dev libfmt-dev libtinyobjloader-dev libmeshoptimizer-dev libfast-float-dev
          libtinygltf-dev)
if [ "${1:-}" = "--tests" ]; then
  packages+=(libgtest-dev libgmock-dev clang-14 libclang-rt-14-dev clang-format-14 clang-tidy-14)
fi
missing=()
for package in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" || missing+=("$package")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

scripts/fetch-demo-mesh.sh "$build/data/bunny.off"

tests=OFF
[ "${1:-}" = "--tests" ] && tests=ON
werror=OFF
[ "${CI:-}" = "true" ] && werror=ON
# shellcheck disable=SC2086
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DNK_BUILD_TESTS=$tests -DNK_WERROR=$werror ${NK_CMAKE_FLAGS:-} >/dev/null
cmake --build "$build" -j"$(nproc)"
