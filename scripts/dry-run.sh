#!/usr/bin/env bash
# The main job, as a user would run it: design a controller from configs/, start the logger, run
# the real-time daemon against the simulated rig for a few seconds, and leave the log, a plot and
# the evaluation against the design goals in out/dry-run/.
#
#   scripts/dry-run.sh                                  # 1DOF, horizontal
#   DRYRUN_RIG=rig2dof-horizontal scripts/dry-run.sh    # design file chosen to match
#   DRYRUN_OVERRUN_POLICY=default scripts/dry-run.sh    # fault on overruns as on the rig
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh

rig=${DRYRUN_RIG:-rig1dof-horizontal}
seconds=${DRYRUN_SECONDS:-6}
source scripts/rigs.sh
design_file=$(design_file_for "$rig")
# A 0.5 rad rest-to-rest move of the shoulder after 0.5 s and back at 3 s (the elbow by 0.3 rad
# on 2DOF rigs), as fast as the rate limits allow: the moves the design goals are stated for;
# `design evaluate` judges each against its plan.
case "$rig" in
  rig2dof-*) reference="seq:hold;r2r:0.5,0.73@0.5;r2r:0,0.73@3|seq:hold;r2r:0.3,0.73@0.5;r2r:0,0.73@3" ;;
  *) reference="seq:hold;r2r:0.5,0.55@0.5;r2r:0,0.55@3" ;;
esac
out=out/dry-run
# The simulated rig has nothing to protect, and a shared or loaded machine (not PREEMPT_RT) misses
# deadlines now and then: judge the tracking, count the overruns (stats.json), do not fault on
# them. The rig's default policy (3 in a row or 10 a second) with DRYRUN_OVERRUN_POLICY=default.
overrun_policy=(--overrun-consecutive 0 --overrun-per-second 0)
if [ "${DRYRUN_OVERRUN_POLICY:-}" = default ]; then overrun_policy=(); fi
mkdir -p "$out"
# rtd-log never overwrites a run file (an existing run.csv would send this run to run.1.csv):
# this script's own output of an earlier time goes first.
rm -f "$out"/run*.csv "$out"/run*.events.jsonl

cargo build --release -q -p design -p rtd
bin=${CARGO_TARGET_DIR:-target}/release

echo "== design synth ($rig)"
"$bin/design" synth "configs/$rig.toml" --design "$design_file" -o "$out/ctl.bin"

echo "== rtd-log + rtd --sim (real time, ${seconds} s)"
"$bin/rtd-log" --rig "$rig" -o "$out/run.csv" --until-daemon-exits \
  --summary-json "$out/log-summary.json" &
logger=$!
trap 'kill $logger 2>/dev/null || true' EXIT
# --allow-non-rt: on a machine without the real-time privileges rtd warns and goes on.
# --allow-root: from a root shell, a dry run may stay root (with only CAP_SYS_NICE, CAP_IPC_LOCK).
# --wait-for-subscribers 1: the loop starts once rtd-log is connected, so it logs every sample.
"$bin/rtd" --controller "$out/ctl.bin" --sim "configs/$rig.toml" --duration "$seconds" \
  --reference "$reference" --allow-non-rt --allow-root --wait-for-subscribers 1 "${overrun_policy[@]}" --stats-json "$out/stats.json"
wait $logger
trap - EXIT

echo "== rtd stats: $(cat "$out/stats.json")"
echo "== rtd-log:   $(cat "$out/log-summary.json")"
"$bin/design" plot "$out/run.csv" -o "$out/run.svg"
"$bin/design" evaluate "$out/run.csv" --rig "configs/$rig.toml" --goals "$design_file" || echo "(some design goals failed: see the table above)"
echo "done: $out/ctl.bin $out/run.csv $out/run.svg"
