#!/usr/bin/env bash
# The whole test suite, from a fresh Debian 12 machine (as root): set-up, build, the GoogleTest
# suite through CTest, the style and static checks (scripts/lint.sh), a short fuzz run of the
# five parsers. With CI=true also the suite again
# built with AddressSanitizer + UndefinedBehaviorSanitizer, and warnings are errors.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh --tests
ctest --test-dir build --output-on-failure -j"$(nproc)"
scripts/lint.sh
scripts/fuzz.sh "${NK_FUZZ_SECONDS:-15}"
if [ "${CI:-}" = "true" ]; then
  NK_BUILD_DIR=build-asan NK_CMAKE_FLAGS="-DNK_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo" scripts/setup.sh --tests
  ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 ctest --test-dir build-asan --output-on-failure -j"$(nproc)"
fi
echo "test: all passed"
