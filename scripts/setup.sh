#!/usr/bin/env bash
# Installs what flexarm needs on a fresh Debian 12 machine. Idempotent: does nothing that is done.
set -euo pipefail

packages=(
  libcomedi-dev   # comedilib.h and libcomedi for the Comedi backend (feature `comedi`)
  libclang-dev    # bindgen parses comedilib.h with libclang
  clang
  rt-tests        # cyclictest, the latency baseline for the benchmarks
  systemd         # systemd-analyze verifies the units
  fonts-dejavu-core  # the font the PNG plots are drawn with
  python3-pip
  jq              # the --help examples pipe JSON through it (design/tests/help_examples.rs)
  chromium        # the panel's headless-browser tests (panel/tests/browser.rs), driven over WebDriver
  chromium-driver
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# The Python telemetry subscriber example needs the iceoryx2 bindings of exactly the crate's version.
if ! python3 -c 'import iceoryx2' 2>/dev/null; then
  echo "setup: installing the iceoryx2 Python package"
  python3 -m pip install -q -r examples/requirements.txt || python3 -m pip install -q --break-system-packages -r examples/requirements.txt
fi
