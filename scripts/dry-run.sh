#!/usr/bin/env bash
# The main job, as a user would run it: design a controller from configs/, start the logger, run
# the real-time daemon against the simulated rig for a few seconds, and leave the log, a plot and
# the evaluation against the design goals in out/dry-run/.
#
#   scripts/dry-run.sh                                  # 1DOF, horizontal
#   DRYRUN_RIG=rig2dof-horizontal scripts/dry-run.sh    # design file chosen to match
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh

rig=${DRYRUN_RIG:-rig1dof-horizontal}
seconds=${DRYRUN_SECONDS:-6}
case "$rig" in
  rig1dof-horizontal) design_file=configs/design-1dof.toml ;;
  rig1dof-vertical) design_file=configs/design-1dof-vertical.toml ;;
  rig2dof-horizontal) design_file=configs/design-2dof.toml ;;
  rig2dof-vertical) design_file=configs/design-2dof-vertical.toml ;;
  *) echo "unknown rig $rig" >&2; exit 2 ;;
esac
# A smooth 0.5 rad move of the shoulder after 0.5 s (and of the elbow by 0.3 rad on 2DOF rigs).
case "$rig" in
  rig2dof-*) reference="seq:hold;move:0.5@0.5|seq:hold;move:0.3@0.5" ;;
  *) reference="seq:hold;move:0.5@0.5" ;;
esac
out=out/dry-run
mkdir -p "$out"

cargo build --release -q -p design -p rtd
bin=${CARGO_TARGET_DIR:-target}/release

echo "== design synth ($rig)"
"$bin/design" synth "configs/$rig.toml" --design "$design_file" -o "$out/ctl.bin"

echo "== rtd-log + rtd --sim (real time, ${seconds} s)"
"$bin/rtd-log" --rig "$rig" -o "$out/run.csv" --until-daemon-exits \
  --summary-json "$out/log-summary.json" &
logger=$!
trap 'kill $logger 2>/dev/null || true' EXIT
sleep 0.5
# --allow-non-rt: on a machine without the real-time privileges rtd warns and goes on.
"$bin/rtd" --controller "$out/ctl.bin" --sim "configs/$rig.toml" --duration "$seconds" \
  --reference "$reference" --allow-non-rt --stats-json "$out/stats.json"
wait $logger
trap - EXIT

echo "== rtd stats: $(cat "$out/stats.json")"
echo "== rtd-log:   $(cat "$out/log-summary.json")"
"$bin/design" plot "$out/run.csv" -o "$out/run.svg"
"$bin/design" evaluate "$out/run.csv" --goals "$design_file" || echo "(some design goals failed: see the table above)"
echo "done: $out/ctl.bin $out/run.csv $out/run.svg"
