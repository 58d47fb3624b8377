#!/usr/bin/env bash
# Style and static checks, run by scripts/test.sh after the build:
#   - clang-format (.clang-format): every C++ file under include/ src/ apps/ tests/ bench/ must
#     already be formatted (format one with `clang-format-14 -i FILE`);
#   - clang-tidy (.clang-tidy, every warning an error) over the library and CLI sources, with the
#     compile commands of the build directory. Tests and benchmarks are left out: GoogleTest's
#     and Google Benchmark's macros trip the bugprone checks in code we do not own.
# Environment: NK_BUILD_DIR (default build), the directory holding compile_commands.json.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${NK_BUILD_DIR:-build}

find include src apps tests bench -name '*.cpp' -o -name '*.hpp' -o -name '*.h' | sort |
  xargs clang-format-14 --dry-run --Werror
echo "lint: clang-format clean"

# clang-tidy prints "N warnings generated" for the suppressed ones in headers; keep only findings.
find src apps -name '*.cpp' | sort |
  xargs -P"$(nproc)" -n4 clang-tidy-14 -p "$build" --quiet 2> >(grep -v 'warnings generated' >&2)
echo "lint: clang-tidy clean"
