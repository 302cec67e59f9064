#!/usr/bin/env bash
# All of flexarm's checks, as CI runs them: formatting, lints, every test (the Comedi feature
# against the libcomedi test double included), and the systemd units.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh

echo "== cargo fmt --check"
cargo fmt --all -- --check
# fuzz/ is outside the workspace (nightly-only); its targets are one line each around fuzz/checks.
rustfmt --edition 2024 --check fuzz/fuzz_targets/*.rs

echo "== cargo clippy (default, pure-Rust build)"
cargo clippy --all-targets -- -D warnings
echo "== cargo clippy (feature comedi)"
cargo clippy -p comedi-sys -p rtd --features rtd/comedi --all-targets -- -D warnings

echo "== tests (fuzz/checks replays the fuzz corpus and the regression inputs)"
if cargo nextest --version >/dev/null 2>&1; then
  cargo nextest run --workspace --features rtd/comedi --no-fail-fast
else
  cargo test --workspace --features rtd/comedi --no-fail-fast
fi

echo "== python package (python/flexarm; its Rust-side checks are in design/tests/handoff.rs)"
PYTHONPATH=python python3 -m unittest discover -s python/tests

echo "== doc tests (nextest does not run them)"
cargo test --workspace --doc --features rtd/comedi

echo "== systemd units"
if command -v systemd-analyze >/dev/null 2>&1; then
  # verify needs the units' /usr/local/bin/rtd{,-log}: systemd/verify.sh checks them in a
  # staging root holding the binaries just built, and prints the security exposure.
  bash systemd/verify.sh "${CARGO_TARGET_DIR:-target}/debug"
else
  echo "systemd-analyze not found: units not verified" >&2
  exit 1
fi
