#!/bin/sh
# Verify the units the way CI does: `systemd-analyze verify` (fails on any warning) and
# `systemd-analyze security --offline=true` (prints the exposure score).
#
#   systemd/verify.sh [BIN_DIR]     BIN_DIR holds rtd, rtd-log and rtd-bridge (default target/debug)
#
# The units name /usr/local/bin/rtd{,-log}; verify checks that these exist, so the units are
# checked inside a staging root holding the built binaries and this system's own units.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
bin=${1:-$here/../target/debug}
root=$(mktemp -d)
trap 'rm -rf "$root"' EXIT
mkdir -p "$root/usr/local/bin" "$root/etc/systemd/system" "$root/usr/lib/systemd"
cp -a /usr/lib/systemd/system "$root/usr/lib/systemd/"
for b in rtd rtd-log rtd-bridge; do
    if [ -x "$bin/$b" ]; then cp "$bin/$b" "$root/usr/local/bin/$b"; else printf '#!/bin/sh\n' >"$root/usr/local/bin/$b"; chmod +x "$root/usr/local/bin/$b"; fi
done
cp "$here/rtd.service" "$here/rtd-log.service" "$here/rtd-bridge.service" "$root/etc/systemd/system/"
out=$(systemd-analyze verify --root="$root" --man=no rtd.service rtd-log.service rtd-bridge.service 2>&1) || { echo "$out"; exit 1; }
if [ -n "$out" ]; then echo "$out"; echo "systemd-analyze verify: warnings" >&2; exit 1; fi
echo "systemd-analyze verify: ok"
for u in rtd.service rtd-log.service rtd-bridge.service; do
    systemd-analyze security --offline=true --root="$root" "$u" 2>/dev/null | tail -1 | sed "s/^/$u: /"
done
