#!/usr/bin/env bash
# The bridge's cost and reach: `rtd --sim` at 1 kHz for BENCH_SECONDS (60) without the bridge,
# then with `rtd-bridge serve` and a remote logger over zenoh (loopback TCP): the loop's wake-up
# latency and compute (rtd --stats-json) side by side, and the samples the remote logger lost and
# its delay above the fastest sample (p50, p99, max). Results as JSON lines in out/bridge-bench/.
#
#   scripts/bridge-bench.sh            # BIN=target/debug by default (deps at opt-level 2)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${BENCH_SECONDS:-60}
bin=${BIN:-${CARGO_TARGET_DIR:-target}/debug}
out=out/bridge-bench
rm -rf "$out"; mkdir -p "$out"
"$bin/design" synth configs/rig1dof-horizontal.toml --design configs/design-1dof.toml -o "$out/ctl.bin" >/dev/null
port=$(( 20000 + RANDOM % 20000 ))
run() {  # $1: label, $2: with bridge (yes/no)
  local rig="bench-$1-$$" pids=()
  "$bin/rtd-log" --rig "$rig" --until-daemon-exits -o "$out/$1-local.csv" --summary-json "$out/$1-local.json" >/dev/null & pids+=($!)
  local wait=1
  if [ "$2" = yes ]; then
    "$bin/rtd-bridge" serve --rig "$rig" --listen "tcp/127.0.0.1:$port" --duration $((seconds + 60)) >/dev/null & pids+=($!)
    "$bin/rtd-bridge" log --rig "$rig" --connect "tcp/127.0.0.1:$port" --after-final 1 --duration $((seconds + 60)) \
      -o "$out/$1-remote.csv" --summary-json "$out/$1-remote.json" >/dev/null & pids+=($!)
    wait=2; sleep 2
  fi
  "$bin/rtd" --controller "$out/ctl.bin" --sim configs/rig1dof-horizontal.toml --telemetry-name "$rig" \
    --lock-dir "$out/lock-$1" --state-dir "$out/state-$1" --duration "$seconds" --allow-non-rt --allow-root \
    --wait-for-subscribers "$wait" --subscriber-timeout 30 --overrun-consecutive 0 --overrun-per-second 0 \
    --reference hold --stats-json "$out/$1-stats.json" >/dev/null 2>"$out/$1-rtd.err"
  wait "${pids[@]}" || true
}
run without no
run with yes
for l in without with; do
  python3 - "$out" "$l" <<'PY'
import json, sys, os
out, l = sys.argv[1:]
s = json.load(open(f"{out}/{l}-stats.json"))
row = {"run": l, "cycles": s["cycles"], "overruns": s["overruns"],
       "latency_ns": s.get("latency_ns"), "compute_ns": s.get("compute_ns")}
r = f"{out}/{l}-remote.json"
if os.path.exists(r):
    j = json.load(open(r))
    row.update(remote_samples=j["samples"], remote_lost=j["lost"], delay_above_min_us=j["delay_above_min_us"])
print(json.dumps(row))
PY
done | tee "$out/summary.jsonl"
