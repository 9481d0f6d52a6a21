#!/usr/bin/env bash
# Installs BUILD into a temporary root (DESTDIR, prefix /usr) and checks what `cmake --install`
# put there: the programs run, the Python module imports from its install location, and a
# separate project (examples/kernels_consumer) configures, builds and runs against the installed
# CMake package. Usage: check_install.sh BUILD_DIR [PYTHON]  (PYTHON: the interpreter; empty:
# no Python check). A CTest case (tests/install) runs it; prints what it checked.
set -euo pipefail
build=$(cd "${1:?usage: check_install.sh BUILD_DIR [PYTHON]}" && pwd)
python=${2:-}
src=$(cd "$(dirname "$0")/.." && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
root=$tmp/root

fail() { echo "check_install: $*" >&2; exit 1; }

DESTDIR=$root cmake --install "$build" --prefix /usr >"$tmp/install.log" ||
  { cat "$tmp/install.log" >&2; fail "cmake --install failed"; }
echo "check_install: installed $(grep -c '^-- Installing' "$tmp/install.log") files into $root"

for f in usr/bin/host-sim usr/include/bracelet/kernels/madgwick.hpp \
         usr/include/bracelet/kernels/arm_fusion.hpp; do
  [[ -f $root/$f ]] || fail "$f: not installed"
done
config=$(find "$root/usr" -name braceletConfig.cmake | head -n1)
[[ -n $config ]] || fail "braceletConfig.cmake: not installed"
echo "check_install: CMake package at ${config#$root}"
if [[ -f $build/bin/bracelet ]]; then
  for f in usr/bin/bracelet usr/lib/systemd/system/bracelet.service etc/bracelet/bracelet.conf; do
    [[ -f $root/$f ]] || fail "$f: not installed"
  done
  "$root/usr/bin/bracelet" --help >/dev/null || fail "installed bracelet --help failed"
fi
"$root/usr/bin/host-sim" help >/dev/null || fail "installed host-sim help failed"

if [[ -n $python ]]; then
  site=$root/usr/lib/python3/dist-packages
  ls "$site"/bracelet*.so >/dev/null 2>&1 || fail "the Python module is not in ${site#$root}"
  where=$(cd "$tmp" && PYTHONPATH=$site "$python" -c 'import bracelet; print(bracelet.__file__)')
  [[ $where == "$site"/* ]] || fail "import bracelet found $where, not the installed module"
  echo "check_install: import bracelet from ${where#$root}"
fi

cmake -S "$src/examples/kernels_consumer" -B "$tmp/consumer" -DCMAKE_PREFIX_PATH="$root/usr" \
  -DCMAKE_BUILD_TYPE=Release >"$tmp/consumer.log" 2>&1 ||
  { cat "$tmp/consumer.log" >&2; fail "the example project does not configure"; }
cmake --build "$tmp/consumer" >>"$tmp/consumer.log" 2>&1 ||
  { cat "$tmp/consumer.log" >&2; fail "the example project does not build"; }
grep -q "bracelet_DIR:PATH=$root" "$tmp/consumer/CMakeCache.txt" ||
  fail "the example project did not find the installed package"
echo "check_install: examples/kernels_consumer built against it: $("$tmp/consumer/orient_still")"
