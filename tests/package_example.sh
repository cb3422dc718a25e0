#!/usr/bin/env bash
# examples/render.c against the installed package (issue 14): installs into
# a temporary prefix, builds the example with pkg-config (cc ... $(pkg-config
# --cflags --libs shearcast)) and with CMake (find_package(shearcast),
# shearcast::shearcast), and checks that both binaries need only
# libshearcast.so.0 of shearcast's libraries (MPI and the rest stay the
# library's own) and write, for a generated phantom and the Debian brain
# (mricron-data), the same bytes as the installed `shearcast render` with
# the same defaults (cmp).
# The static library too: the example linked with libshearcast.a through
# pkg-config --static and through shearcast::shearcast_static needs no
# libshearcast.so and writes the same bytes.
# Then the Python module, imported from P/lib/python3/dist-packages with
# P's libshearcast.so, renders the same pixels.
#   package_example.sh BUILD_DIR SOURCE_DIR [CFLAGS [PYTHON]]
# CFLAGS: what a program needs to link with that build's library (the
# sanitizers of the Asan build, whose libshearcast.so needs their runtime
# loaded first).  PYTHON: the interpreter the module was built for.
set -u
build=$1 src=$2 flags=${3:-} py=${4:-}
. "$(dirname "${BASH_SOURCE[0]}")/cli_checks.bash"
tmp=${SC_TEST_TMP:-/tmp/sc_package_example}
rm -rf "$tmp"; mkdir -p "$tmp"
P=$tmp/prefix
cmake --install "$build" --prefix "$P" >"$tmp/install.log" 2>&1 \
  || { fail "cmake --install: $(tail -3 "$tmp/install.log")"; exit 1; }

export PKG_CONFIG_PATH=$P/lib/pkgconfig
if cc -std=c11 -Wall -Wextra -Werror $flags "$src/examples/render.c" $(pkg-config --cflags --libs shearcast) \
     -Wl,-rpath,"$(pkg-config --variable=libdir shearcast)" -o "$tmp/render-pc" 2>"$tmp/pc.log"; then
  pass "pkg-config build: cc render.c \$(pkg-config --cflags --libs shearcast)"
else
  fail "pkg-config build: $(head -5 "$tmp/pc.log")"
fi
# libshearcast.a in the place of -lshearcast (the linker takes the .so
# beside it otherwise); --static adds the libraries it needs.
static_libs=$(pkg-config --static --libs shearcast | sed 's/-lshearcast\b/-l:libshearcast.a/')
if cc -std=c11 -Wall -Wextra -Werror $flags "$src/examples/render.c" $(pkg-config --cflags shearcast) \
     $static_libs -o "$tmp/render-pc-static" 2>"$tmp/pcs.log"; then
  pass "static pkg-config build: cc render.c \$(pkg-config --static --libs shearcast) with libshearcast.a"
else
  fail "static pkg-config build: $(grep -v 'warning' "$tmp/pcs.log" | head -5)"
fi
if cmake -S "$src/examples" -B "$tmp/cmake" -DCMAKE_PREFIX_PATH="$P" -DCMAKE_BUILD_TYPE=Release \
     -DCMAKE_C_FLAGS="-Wall -Wextra -Werror $flags" -DCMAKE_EXE_LINKER_FLAGS="$flags" \
     >"$tmp/cmake.log" 2>&1 &&
   cmake --build "$tmp/cmake" >>"$tmp/cmake.log" 2>&1; then
  pass "CMake build: find_package(shearcast), shearcast::shearcast and shearcast::shearcast_static"
else
  fail "CMake build: $(tail -5 "$tmp/cmake.log")"
fi

for exe in "$tmp/render-pc-static" "$tmp/cmake/render-static"; do
  [ -x "$exe" ] || { fail "$exe not built"; continue; }
  needed=$(objdump -p "$exe" | awk '$1 == "NEEDED" {print $2}' | tr '\n' ' ')
  case "$needed" in
    *libshearcast*) fail "$(basename "$exe") needs libshearcast: $needed" ;;
    *) pass "$(basename "$exe"): libshearcast.a linked in, needs $needed" ;;
  esac
done
for exe in "$tmp/render-pc" "$tmp/cmake/render"; do
  [ -x "$exe" ] || continue
  needed=$(objdump -p "$exe" | awk '$1 == "NEEDED" {print $2}' | tr '\n' ' ')
  case "$needed" in
    *libshearcast.so.0*) case "$needed" in *mpi*|*png*|*nifti*|*teem*|*websockets*)
                           fail "$(basename "$exe") needs more than libshearcast: $needed" ;;
                         *) pass "$(basename "$exe") needs $needed" ;; esac ;;
    *) fail "$(basename "$exe") does not need libshearcast.so.0: $needed" ;;
  esac
done

inputs=(demo:shepp-logan:96)
brain=${SC_BRAIN:-/usr/share/mricron/templates/ch2.nii.gz}
if [ -f "$brain" ]; then inputs+=("$brain")
elif [ -n "${CI:-}" ]; then fail "$brain missing under CI (install mricron-data)"
else echo "skip: $brain missing (only the phantom)"; fi
for in in "${inputs[@]}"; do
  name=$(basename "$in" | tr ':' '_')
  "$P/bin/shearcast" render "$in" -o "$tmp/$name.cli.png" || { fail "shearcast render $in"; continue; }
  for exe in "$tmp/render-pc" "$tmp/cmake/render" "$tmp/render-pc-static" "$tmp/cmake/render-static"; do
    [ -x "$exe" ] || continue
    out=$tmp/$name.$(basename "$(dirname "$exe")").$(basename "$exe").png
    if ! err=$("$exe" "$in" "$out" 2>&1); then
      fail "$(basename "$exe") $in: $err"
    elif cmp -s "$out" "$tmp/$name.cli.png"; then
      pass "$(basename "$exe") $in: the same bytes as shearcast render ($(stat -c %s "$out") B)"
    else
      fail "$(basename "$exe") $in: differs from shearcast render ($(cmp "$out" "$tmp/$name.cli.png" | head -1))"
    fi
  done
done

# Python from the prefix: the module and the library it loads are P's.
if [ -x "$py" ] && "$py" -c "import numpy" 2>/dev/null; then
  pre=""
  [ -n "$flags" ] && pre="$(gcc -print-file-name=libasan.so) $(gcc -print-file-name=libubsan.so)"
  for in in "${inputs[@]}"; do
    name=$(basename "$in" | tr ':' '_')
    out=$(LD_PRELOAD=$pre ASAN_OPTIONS=detect_leaks=0 PYTHONPATH=$P/lib/python3/dist-packages \
      "$py" -c '
import sys, numpy, shearcast
img = shearcast.render(shearcast.load(sys.argv[1]))
ref = shearcast.read_png(sys.argv[2])
libs = [l.split()[-1] for l in open("/proc/self/maps") if "libshearcast.so" in l]
print(shearcast.__file__, sorted(set(libs)), img.shape, numpy.array_equal(img, ref))
' "$in" "$tmp/$name.cli.png" 2>&1)
    case "$out" in
      "$P/lib/python3/dist-packages/shearcast/__init__.py ['$P/lib/libshearcast.so.0.1.0'] (512, 512, 3) True")
        pass "python from P: render($in) = shearcast render (module and library from P)" ;;
      *) fail "python from P, $in: $out" ;;
    esac
  done
elif [ -n "${CI:-}" ]; then
  fail "no Python module or numpy under CI (python3-dev, python3-numpy)"
else
  echo "skip: the Python module (no module built or no numpy)"
fi

# Errors come back with the library's message: a missing file.
err=$("$tmp/render-pc" "$tmp/nope.nii" "$tmp/x.png" 2>&1); rc=$?
case "$rc:$err" in
  "1:render: $tmp/nope.nii"*) pass "a missing input: exit 1, '$err'" ;;
  *) fail "a missing input: exit $rc, '$err'" ;;
esac

[ $fails -eq 0 ] || { echo "$fails failed"; exit 1; }
echo "all passed"
