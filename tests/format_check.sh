#!/usr/bin/env bash
# Fails if any C++ source differs from what clang-format (.clang-format) would write.
set -euo pipefail
cd "${1:-$(dirname "$0")/..}"
files=$(git ls-files '*.h' '*.cpp' 2>/dev/null || find . -name '*.h' -o -name '*.cpp' | grep -v build)
[ -z "$files" ] && exit 0
clang-format --dry-run -Werror $files
