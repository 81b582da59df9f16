#!/usr/bin/env bash
# Fails if any C++ source differs from what clang-format (.clang-format) would write, or a
# test name holds a character that ctest cannot pass through.
set -euo pipefail
cd "${1:-$(dirname "$0")/..}"
files=$(git ls-files '*.h' '*.cpp' 2>/dev/null || find . -name '*.h' -o -name '*.cpp' | grep -v build)
[ -z "$files" ] && exit 0
clang-format --dry-run -Werror $files
# ctest (catch_discover_tests) cuts a test name at ';': such a test would run nothing and pass
if grep -n 'TEST_CASE("[^"]*;' $files; then
    echo "a TEST_CASE name above contains ';' (ctest would run nothing for it)" >&2
    exit 1
fi
