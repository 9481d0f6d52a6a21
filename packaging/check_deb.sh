#!/usr/bin/env bash
# Checks the Debian package `make deb` wrote (BUILD/deb/bracelet-node_*.deb): its control data
# and contents (dpkg-deb --info / --contents), then unpacks it into a temporary root (dpkg -x)
# and runs the program from there with the packaged example configuration, which must be read
# without a configuration error (exit 2) and stop at the missing devices (exit 1); the unit must
# run that configuration, and the configuration be a conffile.
# Usage: check_deb.sh BUILD_DIR. .ci/run runs it after `make deb`.
set -euo pipefail
build=${1:?usage: check_deb.sh BUILD_DIR}
fail() { echo "check_deb: $*" >&2; exit 1; }
debs=("$build"/deb/bracelet-node_*.deb)
[[ -f ${debs[0]} ]] || fail "no $build/deb/bracelet-node_*.deb (run make deb)"
(( ${#debs[@]} == 1 )) || fail "more than one package in $build/deb: ${debs[*]}"
deb=${debs[0]}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

dpkg-deb --info "$deb" >"$tmp/info"
for field in "Package: bracelet-node" "Version: " "Architecture: " "Depends: .*libgpiod"; do
  grep -q "^ $field" "$tmp/info" || fail "control: no '$field' (dpkg-deb --info)"
done
grep -q "conffiles" "$tmp/info" || fail "control: no conffiles"
dpkg-deb --contents "$deb" >"$tmp/contents"
for f in ./usr/bin/bracelet ./usr/lib/systemd/system/bracelet.service ./etc/bracelet/bracelet.conf \
         ./usr/share/doc/bracelet-node/README.md; do
  grep -q " $f\$" "$tmp/contents" || fail "contents: no $f (dpkg-deb --contents)"
done
grep -q "host-sim\|include/" "$tmp/contents" && fail "contents: host or dev files in the node package"
echo "check_deb: $(basename "$deb"): $(grep -c . "$tmp/contents") entries, $(grep '^ Depends' "$tmp/info")"

dpkg -x "$deb" "$tmp/root"
bin=$tmp/root/usr/bin/bracelet
conf=$tmp/root/etc/bracelet/bracelet.conf
"$bin" --help >/dev/null || fail "bracelet --help failed"
set +e
"$bin" --config "$conf" --max-ticks 1 >"$tmp/run.out" 2>"$tmp/run.err"
rc=$?
set -e
[[ $rc -eq 1 ]] || { cat "$tmp/run.err" >&2; fail "the packaged configuration: exit $rc, expected 1 (devices missing)"; }
echo "check_deb: unpacked into a test root; the packaged configuration reads, then: $(head -n1 "$tmp/run.err")"
unit=$tmp/root/usr/lib/systemd/system/bracelet.service
grep -q '^ExecStart=bracelet --config /etc/bracelet/bracelet.conf$' "$unit" ||
  fail "bracelet.service: ExecStart does not run the packaged configuration"
grep -qx '/etc/bracelet/bracelet.conf' <(dpkg-deb --ctrl-tarfile "$deb" | tar -xO ./conffiles) ||
  fail "conffiles: /etc/bracelet/bracelet.conf is not a conffile"
echo "check_deb: the unit runs /etc/bracelet/bracelet.conf, a conffile"
