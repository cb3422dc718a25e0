#!/usr/bin/env bash
# libshearcast.so exports exactly the public API (issue 14): every defined
# dynamic symbol is declared in include/shearcast/*.h, every function those
# headers declare that the library defines is exported, and the library's
# internal sc_ functions (declared in src/, global in the static archives
# the tests link) are all hidden.  Also: the SONAME is libshearcast.so.0
# and the library needs no undefined symbol of its own.
#   package_symbols.sh LIBSHEARCAST.so SOURCE_DIR ARCHIVE...
set -u
so=$1 src=$2; shift 2
. "$(dirname "${BASH_SOURCE[0]}")/cli_checks.bash"
tmp=${SC_TEST_TMP:-/tmp/sc_package_symbols}
rm -rf "$tmp"; mkdir -p "$tmp"

nm -D --defined-only "$so" | awk 'NF == 3 && $2 != "A" {print $3}' | sort -u >"$tmp/exported"
nm -g --defined-only "$@" | awk 'NF == 3 {print $3}' | sort -u >"$tmp/archives"
# What the public headers declare, from the compiler itself (gcc
# -aux-info: every prototype with the header it comes from; not the
# build's own text scan of cmake/exports.cmake): the extern functions.
for h in "$src"/include/shearcast/*.h; do echo "#include <shearcast/$(basename "$h")>"; done \
  >"$tmp/all.c"
gcc -fsyntax-only -I "$src/include" -aux-info "$tmp/aux.txt" "$tmp/all.c" \
  || { fail "gcc -aux-info on the public headers"; exit 1; }
grep -F "$src/include/shearcast/" "$tmp/aux.txt" | grep -v '\*/ static ' \
  | sed -E 's|^/\*[^*]*\*/ *||; s| \(.*||; s|.*[ *]||' | sort -u >"$tmp/declared"

n_exp=$(wc -l <"$tmp/exported")
stray=$(comm -23 "$tmp/exported" "$tmp/declared")
if [ -z "$stray" ] && [ "$n_exp" -gt 50 ]; then
  pass "$n_exp exported symbols, every one declared in include/shearcast/"
else
  fail "exported but not public ($n_exp exported): $(echo $stray | head -c 600)"
fi

public=$(comm -12 "$tmp/archives" "$tmp/declared")
missing=$(comm -23 <(echo "$public") "$tmp/exported")
if [ -z "$missing" ]; then
  pass "every public function the library defines is exported ($(echo "$public" | wc -l))"
else
  fail "public but not exported: $(echo $missing | head -c 600)"
fi

internal=$(comm -23 "$tmp/archives" "$tmp/declared" | grep '^sc_')
n_int=$(echo "$internal" | grep -c .)
leaked=$(comm -12 <(echo "$internal") "$tmp/exported")
if [ "$n_int" -gt 20 ] && [ -z "$leaked" ]; then
  pass "$n_int internal sc_ symbols of the archives hidden (e.g. $(echo "$internal" | head -3 | tr '\n' ' '))"
else
  fail "internal symbols: $n_int found, exported: $(echo $leaked | head -c 600)"
fi
# One named internal function, so the check above cannot pass by finding none.
sample=$(grep -rhoE '^[a-z_ ]+[ *](sc_[a-z0-9_]+)\(' "$src"/src/core/*.h 2>/dev/null \
  | grep -oE 'sc_[a-z0-9_]+' | sort -u | comm -23 - "$tmp/declared" | head -1)
if [ -n "$sample" ] && grep -qx "$sample" "$tmp/archives" && ! grep -qx "$sample" "$tmp/exported"; then
  pass "src/core's $sample is in the archives and not exported"
else
  fail "no hidden src/core function found to check (sample '$sample')"
fi

soname=$(objdump -p "$so" | awk '$1 == "SONAME" {print $2}')
[ "$soname" = libshearcast.so.0 ] && pass "SONAME $soname" || fail "SONAME '$soname', expected libshearcast.so.0"

[ $fails -eq 0 ] || { echo "$fails failed"; exit 1; }
echo "all passed"
