#!/usr/bin/env bash
# The installed package (issue 14): `cmake --install BUILD --prefix P` into
# a temporary prefix gives the public headers, libshearcast.so.0 (SONAME),
# shearcast.pc, the CMake package, the shearcast command, the web client
# that the installed `shearcast serve` serves, and shearcast(1) with every
# option of every command's --help.
#   package_install.sh BUILD_DIR SOURCE_DIR
set -u
build=$1 src=$2
. "$(dirname "${BASH_SOURCE[0]}")/cli_checks.bash"
tmp=${SC_TEST_TMP:-/tmp/sc_package_install}
rm -rf "$tmp"; mkdir -p "$tmp"
P=$tmp/prefix

if cmake --install "$build" --prefix "$P" >"$tmp/install.log" 2>&1; then
  pass "cmake --install --prefix $P"
else
  fail "cmake --install: $(tail -3 "$tmp/install.log")"; exit 1
fi

missing=""
for h in "$src"/include/shearcast/*.h; do
  [ -f "$P/include/shearcast/$(basename "$h")" ] || missing="$missing $(basename "$h")"
done
[ -z "$missing" ] && pass "every public header in P/include/shearcast" || fail "headers missing:$missing"

for f in lib/libshearcast.so lib/libshearcast.so.0 lib/pkgconfig/shearcast.pc \
         lib/cmake/shearcast/shearcastConfig.cmake lib/cmake/shearcast/shearcastConfigVersion.cmake \
         bin/shearcast share/shearcast/web/index.html share/man/man1/shearcast.1; do
  [ -e "$P/$f" ] && pass "P/$f" || fail "P/$f missing"
done
soname=$(objdump -p "$P/lib/libshearcast.so" | awk '$1 == "SONAME" {print $2}')
[ "$soname" = libshearcast.so.0 ] && pass "installed SONAME $soname" || fail "SONAME '$soname'"

# pkg-config: a program of the public API links with --libs alone; MPI and
# the other libraries only in the private fields.
export PKG_CONFIG_PATH=$P/lib/pkgconfig
libs=$(pkg-config --libs shearcast) || fail "pkg-config --libs shearcast"
case "$libs" in
  *-lshearcast*) case "$libs" in *-lmpi*|*-lnifti*|*-lteem*) fail "--libs leaks private libraries: $libs" ;;
                   *) pass "pkg-config --libs: $libs" ;; esac ;;
  *) fail "pkg-config --libs lacks -lshearcast: $libs" ;;
esac
[ "$(pkg-config --modversion shearcast)" = "$("$P/bin/shearcast" --version | awk '{print $2}')" ] \
  && pass "pkg-config version = shearcast --version" || fail "version mismatch"
# MPI stays the library's own: the installed headers never include mpi.h.
if grep -lE '#include *<(mpi|png|nifti|teem|jansson|libwebsockets|turbojpeg)' "$P"/include/shearcast/*.h; then
  fail "installed headers include a dependency's header"
else
  pass "installed headers include no dependency's header"
fi

# The man page: every option of every command's --help, and groff reads it
# without a warning.
man=$P/share/man/man1/shearcast.1
nmiss=0
for cmd in render info handlers demo serve client bench; do
  for o in $("$P/bin/shearcast" $cmd --help | grep -oE '^  (-[a-z], )?--[a-z0-9-]+' | grep -oE -- '--[a-z0-9-]+'); do
    grep -qF -- "$(printf '%s' "$o" | sed 's/-/\\-/g')" "$man" || { nmiss=$((nmiss + 1)); echo "  man page lacks $cmd $o"; }
  done
done
[ $nmiss -eq 0 ] && pass "the man page has every option of every command's --help" \
  || fail "$nmiss options missing from the man page"
if command -v groff >/dev/null; then
  warn=$(groff -man -Tutf8 -ww -z "$man" 2>&1)
  [ -z "$warn" ] && pass "groff -ww reads shearcast.1 without warnings" || fail "groff: $warn"
fi

# The installed serve serves the installed web client (a marker added to
# the installed index.html comes back), not the source tree's.
echo "<!-- installed copy $$ -->" >>"$P/share/shearcast/web/index.html"
TMPDIR=$tmp "$P/bin/shearcast" serve --port 0 >"$tmp/serve.out" 2>"$tmp/serve.err" &
pid=$!
for _ in $(seq 100); do [ -s "$tmp/serve.out" ] && break; sleep 0.1; done
url=$(head -1 "$tmp/serve.out")
page=$(curl -s --max-time 10 "$url" 2>&1)
case "$page" in
  *"installed copy $$"*) pass "installed serve serves P/share/shearcast/web" ;;
  *) fail "installed serve did not serve the installed index.html ($url: $(echo "$page" | head -c 200))" ;;
esac
kill -TERM $pid 2>/dev/null; wait $pid 2>/dev/null

[ $fails -eq 0 ] || { echo "$fails failed"; exit 1; }
echo "all passed"
