#!/usr/bin/env bash
# The panel's screenshots in docs/panel/: the headless-browser tests, run with
# FLEXARM_PANEL_SCREENSHOTS set, save each section they pass through as <section>.png.
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p docs/panel
cargo build -p design -p rtd --bins
FLEXARM_PANEL_SCREENSHOTS="$PWD/docs/panel" cargo test -p panel --test browser -- --test-threads 1
ls -l docs/panel/*.png
