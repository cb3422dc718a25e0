# Sourced by tests/cli_render.sh and tests/cli_serve.sh: counted checks and
# the check that a command fails the way the CLI promises (exit status 2,
# one line on stderr containing a given text).
fails=0
pass() { echo "ok   $1"; }
fail() { echo "FAIL $1"; fails=$((fails + 1)); }

# expect_error NAME SUBSTRING CMD...: exit status 2, one line on stderr with SUBSTRING
expect_error() {
  local name=$1 want=$2; shift 2
  local err rc
  err=$("$@" 2>&1 >/dev/null); rc=$?
  if [ $rc -ne 2 ]; then fail "$name: exit $rc, expected 2 ($err)"; return; fi
  if [ "$(printf '%s\n' "$err" | wc -l)" -ne 1 ]; then fail "$name: more than one line: $err"; return; fi
  case "$err" in *"$want"*) pass "$name: $err" ;; *) fail "$name: '$err' lacks '$want'" ;; esac
}
