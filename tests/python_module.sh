#!/usr/bin/env bash
# Runs tests/python/test_module.py with the build tree's module
# (build/python): python_module.sh PYTHON PYTHONPATH SHEARCAST [asan].
# The module needs numpy (python3-numpy) and Python's headers at build time
# (python3-dev): without them the test skips (77), or fails under CI.
# With "asan" (the Asan build) the sanitizer runtimes are preloaded into
# the uninstrumented interpreter, and its own leaks at exit are not
# reported (the library's are found by the C tests).
set -u
py=$1 path=$2 bin=$3 asan=${4:-}
tmp=${SC_TEST_TMP:-/tmp/sc_python_module}
rm -rf "$tmp"; mkdir -p "$tmp"
skip() { echo "$1"; [ -n "${CI:-}" ] && exit 1; exit 77; }
[ -x "$py" ] || skip "no Python module built (python3-dev missing at configure time)"
"$py" -c "import numpy" 2>/dev/null || skip "$py has no numpy (python3-numpy)"
if [ "$asan" = asan ]; then
  export LD_PRELOAD="$(gcc -print-file-name=libasan.so) $(gcc -print-file-name=libubsan.so)"
  export ASAN_OPTIONS=detect_leaks=0
fi
PYTHONPATH=$path exec "$py" "$(dirname "${BASH_SOURCE[0]}")/python/test_module.py" "$bin" "$tmp"
