#!/usr/bin/env bash
# Builds the libFuzzer targets with clang-14 (ASan + UBSan) in build-fuzz and runs each parser's
# fuzzer for SECONDS (default 15), seeded with the real files of ../shared/data when present.
# A crash, leak, timeout or out-of-memory fails the run; the reproducer is left in build-fuzz/.
# usage: scripts/fuzz.sh [SECONDS]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-15}
build=build-fuzz
werror=OFF
[ "${CI:-}" = "true" ] && werror=ON  # as scripts/setup.sh: warnings are errors under CI
CXX=clang++-14 cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Debug -DNK_BUILD_FUZZ=ON -DNK_BUILD_TESTS=OFF -DNK_NATIVE=OFF \
  -DNK_WERROR=$werror >/dev/null
cmake --build "$build" -j"$(nproc)" --target nk_fuzz_obj nk_fuzz_off nk_fuzz_ply nk_fuzz_stl nk_fuzz_gltf >/dev/null
data=../shared/data
for format in obj off ply stl gltf; do
  corpus="$build/corpus-$format"
  mkdir -p "$corpus"
  if [ -d "$data" ]; then
    find "$data" -iname "*.$format" -size -300k -exec cp {} "$corpus/" \; 2>/dev/null || true
    [ "$format" = gltf ] && find "$data" -iname "*.glb" -size -300k -exec cp {} "$corpus/" \; 2>/dev/null || true
  fi
  echo "fuzz: $format for ${seconds}s"
  (cd "$build" && ./nk_fuzz_$format -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=10 \
      -max_len=65536 -print_final_stats=0 "corpus-$format" 2>"fuzz-$format.log") || {
    tail -40 "$build/fuzz-$format.log" >&2
    echo "fuzz: $format FAILED (log: $build/fuzz-$format.log)" >&2
    exit 1
  }
done
echo "fuzz: all parsers ran ${seconds}s each without a crash"
