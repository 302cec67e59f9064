#!/usr/bin/env bash
# Runs one cargo-fuzz target for a while (outside CI: needs nightly and cargo-fuzz) and
# minimises its corpus afterwards, printing libFuzzer's final statistics.
#   scripts/fuzz.sh <target> [seconds=600]
# Targets: ctl_bin rig_config design_config reference_spec command (see RELIABILITY.md).
# One job, one worker, normal priority. The corpus grows in fuzz/corpus/<target>/ and is
# merged back into a minimal set (`cargo fuzz cmin`); crashes land in fuzz/artifacts/<target>/.
set -euo pipefail
cd "$(dirname "$0")/../fuzz"
target=${1:?usage: scripts/fuzz.sh <target> [seconds]}
secs=${2:-600}
mkdir -p "corpus/$target"
# Builds go to fuzz/target (or $CARGO_TARGET_DIR/fuzz); -s none: safe Rust, panics are the bugs.
opts=(--sanitizer none ${CARGO_TARGET_DIR:+--target-dir "$CARGO_TARGET_DIR/fuzz"})
cargo +nightly fuzz run "${opts[@]}" "$target" "corpus/$target" -- \
  -max_total_time="$secs" -jobs=1 -workers=1 -rss_limit_mb=2048 -timeout=10 \
  -print_final_stats=1 2>&1 | tee "/tmp/fuzz-$target.log" | grep -E '^(#|==|stat::|Done|INFO: seed)|panicked|Crash|crash-' || true
cargo +nightly fuzz cmin "${opts[@]}" "$target" "corpus/$target" >/dev/null 2>&1
echo "corpus/$target after cmin: $(ls "corpus/$target" | wc -l) files, $(du -sh "corpus/$target" | cut -f1)"
