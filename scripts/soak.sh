#!/usr/bin/env bash
# Soak test (outside CI): the real-time dry run at 1 kHz for 30 minutes with
# rtd-log attached. Reports the wake-up latency percentiles and histogram, overruns, lost
# samples, and the resident memory (VmRSS) of rtd at the start, after 1 minute and at the end.
# What it must show: 0 lost samples, VmRSS unchanged after the first minute, no overrun-policy
# fault (rtd ends `safe`, not `fault`).
#
#   scripts/soak.sh                        # 30 min, 1DOF horizontal, figures in out/soak/
#   SOAK_MINUTES=2 scripts/soak.sh         # a short check of the script itself
#   SOAK_RTD_ARGS="--overrun-per-second 0" scripts/soak.sh   # extra rtd arguments
#
# rtd sleeps every period, so it may run its loop under SCHED_FIFO (it does where this user may;
# --allow-non-rt makes it warn and go on where not). From a root shell it needs --allow-root (a
# dry run: it stays uid 0 but keeps only CAP_SYS_NICE and CAP_IPC_LOCK).
set -euo pipefail
cd "$(dirname "$0")/.."

rig=${SOAK_RIG:-rig1dof-horizontal}
minutes=${SOAK_MINUTES:-30}
out=${SOAK_OUT:-out/soak}
source scripts/rigs.sh
design_file=$(design_file_for "$rig")
# Extra arguments for rtd, e.g. SOAK_RTD_ARGS="--overrun-consecutive 0 --overrun-per-second 0"
# to measure a machine that cannot hold the default overrun policy (3 in a row or 10 a second).
read -r -a rtd_args <<<"${SOAK_RTD_ARGS:-}"
# Keep the arm moving all the time: a ±0.3 rad square wave of 10 s period per joint.
case "$rig" in
  rig2dof-*) reference="square:0.3,0.1|square:0.2,0.1" ;;
  *) reference="square:0.3,0.1" ;;
esac
seconds=$((minutes * 60))
as_root=()
if [ "$(id -u)" = 0 ]; then as_root=(--allow-root); fi
mkdir -p "$out"
# rtd-log never overwrites a run file (an existing run.csv would send this run to run.1.csv):
# this script's own output of an earlier time goes first.
rm -f "$out"/run*.csv "$out"/run*.events.jsonl

cargo build --release -q -p design -p rtd
bin=${CARGO_TARGET_DIR:-target}/release

echo "== design synth ($rig)"
"$bin/design" synth "configs/$rig.toml" --design "$design_file" -o "$out/ctl.bin" >/dev/null

rss_kib() { awk '/^VmRSS:/ { print $2 }' "/proc/$1/status" 2>/dev/null || echo 0; }

echo "== rtd-log + rtd --sim, real time at 1 kHz for $minutes min (started $(date -u +%FT%TZ))"
"$bin/rtd-log" --rig "$rig" -o "$out/run.csv" --until-daemon-exits \
  --summary-json "$out/log-summary.json" >"$out/rtd-log.txt" &
logger=$!
trap 'kill $logger $rtd 2>/dev/null || true' EXIT
"$bin/rtd" --controller "$out/ctl.bin" --sim "configs/$rig.toml" --duration "$seconds" \
  --reference "$reference" --allow-non-rt --wait-for-subscribers 1 "${as_root[@]}" "${rtd_args[@]}" \
  --stats-json "$out/stats.json" 2>"$out/rtd.txt" &
rtd=$!

# Start: once armed (2 s in); 1 minute; end: 5 s before the duration is over (or when rtd
# ends early, on a fault: then it reads 0).
started=$SECONDS
sleep 2
rss_start=$(rss_kib $rtd)
sleep 58
rss_1min=$(rss_kib $rtd)
while kill -0 $rtd 2>/dev/null && ((SECONDS - started < seconds - 5)); do sleep 5; done
rss_end=$(rss_kib $rtd)
rc=0
wait $rtd || rc=$?
wait $logger || true
trap - EXIT

python3 - "$out" "$rss_start" "$rss_1min" "$rss_end" "$rc" "$minutes" <<'EOF'
import json, sys
out, rss0, rss1, rss2, rc, minutes = sys.argv[1], *map(int, sys.argv[2:])
stats = json.load(open(f"{out}/stats.json"))
log = json.load(open(f"{out}/log-summary.json"))
report = {
    "minutes": minutes,
    "rtd_exit_code": rc,
    "final_state": stats["final_state"],
    "cycles": stats["cycles"],
    "overruns": stats["overruns"],
    "latency_ns": stats["latency_ns"],
    "compute_ns": stats["compute_ns"],
    "samples_logged": log["samples"],
    "lost_samples": log["lost"],
    "latency_histogram": log["latency_histogram"],
    "vmrss_kib": {"start": rss0, "after_1_min": rss1, "end": rss2},
}
json.dump(report, open(f"{out}/soak.json", "w"), indent=2)
print(f"final state {stats['final_state']} (rtd exit {rc}), {stats['cycles']} cycles, "
      f"{stats['overruns']} overruns; rtd-log {log['samples']} samples, {log['lost']} lost")
for k in ("latency_ns", "compute_ns"):
    p = stats[k]
    print(f"{k:11} p50 {p['p50']:>8} p99 {p['p99']:>8} p99.9 {p['p999']:>8} max {p['max']:>9}")
print("wake-up latency histogram (rtd-log):")
lo = 0
for b in log["latency_histogram"]:
    hi = b["below_us"]
    label = f"[{lo}, {hi}) us" if hi is not None else f">= {lo} us"
    print(f"  {label:>16} {b['count']:>9}")
    lo = hi if hi is not None else lo
print(f"VmRSS of rtd, KiB: start {rss0}, after 1 min {rss1}, end {rss2}")
ok = (stats["final_state"] == "safe" and log["lost"] == 0 and rss2 == rss1 and rc == 0)
print("soak:", "PASS" if ok else "FAIL", f"(figures in {out}/soak.json)")
sys.exit(0 if ok else 1)
EOF
