#!/usr/bin/env bash
# Wake-up latency of rtd's loop against cyclictest's on this machine, in one run:
#   1. rtd --sim (1DOF, 1 kHz, SCHED_FIFO 80, CPU 1) with rtd-log attached, and cyclictest at the
#      same priority and period on CPU 0 beside it, 60 s; then the same with the CPUs swapped
#      (so that neither side is favoured by the CPU that takes more interrupts);
#   2. the same rtd run with a second subscriber that never reads (a stalled one), 30 s;
#   3. rtd at 10 kHz with rtd-log, 60 s (lost samples);
#   4. rtd --sim 2DOF horizontal at 1 kHz with rtd-log, 60 s (compute time of the 2DOF step).
# Needs root (SCHED_FIFO, mlockall) and a release build: cargo build --release -p design -p rtd.
#   bash rtd/benches/latency.sh            # prints a Markdown table for BENCHMARKS.md
set -euo pipefail
cd "$(dirname "$0")/../.."
bin=${CARGO_TARGET_DIR:-target}/release
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
secs=${LATENCY_SECONDS:-60}

"$bin/design" synth configs/rig1dof-horizontal.toml --design configs/design-1dof.toml -o "$out/ctl1k.bin" >/dev/null
sed 's/^ts *=.*/ts = 0.0001/' configs/design-1dof.toml > "$out/design-10k.toml"
"$bin/design" synth configs/rig1dof-horizontal.toml --design "$out/design-10k.toml" -o "$out/ctl10k.bin" >/dev/null
"$bin/design" synth configs/rig2dof-horizontal.toml --design configs/design-2dof.toml -o "$out/ctl2dof.bin" >/dev/null

run_rtd() { # name ctl seconds cpu rig [stalled]
  local name=$1 ctl=$2 s=$3 cpu=$4 rig=$5 stalled=${6:-}
  "$bin/rtd-log" --rig "$rig" -o "$out/$name.csv" --until-daemon-exits --summary-json "$out/$name.log.json" >/dev/null &
  local logger=$!
  local stall=""
  if [ -n "$stalled" ]; then
    python3 examples/subscriber.py --rig "$rig" --timeout 10 --stall $((s + 2)) &
    stall=$!
  fi
  sleep 0.5
  "$bin/rtd" --controller "$ctl" --sim "configs/$rig.toml" --duration "$s" --cpu "$cpu" --allow-root \
    --reference "sine:0.3,0.5" --overrun-consecutive 0 --overrun-per-second 0 \
    --stats-json "$out/$name.stats.json" >/dev/null 2>"$out/$name.err" || true
  wait $logger || true
  if [ -n "$stall" ]; then
    kill "$stall" 2>/dev/null || true
    wait "$stall" 2>/dev/null || true
  fi
}
beside_cyclictest() { # name rtd-cpu cyclictest-cpu
  cyclictest -q -m -p 80 -i 1000 -t 1 -a "$3" -D "${secs}s" -h 2000 > "$out/cyclictest-$1.txt" &
  local cyc=$!
  run_rtd "$1" "$out/ctl1k.bin" "$secs" "$2" rig1dof-horizontal
  wait $cyc
}

beside_cyclictest rtd1k 1 0
beside_cyclictest rtd1k_swapped 0 1
run_rtd stalled "$out/ctl1k.bin" $((secs / 2)) 1 rig1dof-horizontal stalled
run_rtd rtd10k "$out/ctl10k.bin" "$secs" 1 rig1dof-horizontal
run_rtd rtd2dof "$out/ctl2dof.bin" "$secs" 1 rig2dof-horizontal

python3 - "$out" <<'PY'
import json, sys, os
out = sys.argv[1]
def hist_pct(path):
    counts = {}
    for line in open(path):
        if line.startswith('#') or not line.strip(): continue
        f = line.split()
        if len(f) >= 2 and f[0].isdigit(): counts[int(f[0])] = int(f[1])
    total = sum(counts.values()); acc = 0; res = {}
    for q, k in ((0.5, 'p50'), (0.99, 'p99'), (0.999, 'p999')):
        acc = 0
        for us in sorted(counts):
            acc += counts[us]
            if acc >= q * total: res[k] = us * 1000; break
    res['max'] = max((us for us, c in counts.items() if c), default=0) * 1000
    for line in open(path):
        if line.startswith('# Max Latencies'): res['max'] = int(line.split()[-1]) * 1000
    return res
def load(n):
    s = json.load(open(os.path.join(out, n + '.stats.json')))
    l = json.load(open(os.path.join(out, n + '.log.json')))
    return s, l
print("| run | cycles | overruns | lost (rtd-log) | latency p50 / p99 / p99.9 / max µs | compute p50 / p99 / max µs | final |")
print("|---|---|---|---|---|---|---|")
f = lambda d: " / ".join(f"{d[k]/1000:.1f}" for k in ('p50', 'p99', 'p999', 'max'))
g = lambda d: " / ".join(f"{d[k]/1000:.1f}" for k in ('p50', 'p99', 'max'))
cyc = {}
for n, cpu in (('rtd1k', 0), ('rtd1k_swapped', 1)):
    cyc[n] = hist_pct(os.path.join(out, f'cyclictest-{n}.txt'))
rows = {}
for n, label in (('rtd1k', 'rtd --sim 1DOF 1 kHz + rtd-log, CPU 1'),
                 ('rtd1k_swapped', 'rtd --sim 1DOF 1 kHz + rtd-log, CPU 0'),
                 ('stalled', 'rtd --sim 1DOF 1 kHz + rtd-log + a stalled subscriber, CPU 1'),
                 ('rtd10k', 'rtd --sim 1DOF 10 kHz + rtd-log, CPU 1'),
                 ('rtd2dof', 'rtd --sim 2DOF 1 kHz + rtd-log, CPU 1')):
    if n in cyc:
        print(f"| cyclictest 1 kHz, prio 80, CPU {0 if n == 'rtd1k' else 1}, beside the next row | | | | {f(cyc[n])} | | |")
    s, l = load(n); rows[n] = s
    print(f"| {label} | {s['cycles']} | {s['overruns']} | {l['lost']} | {f(s['latency_ns'])} | {g(s['compute_ns'])} | {s['final_state']} |")
print()
keys = ('p50', 'p99', 'p999', 'max')
for n in cyc:
    r = rows[n]['latency_ns']
    print(f"ratio rtd / cyclictest ({n}): " + ", ".join(f"{k} {r[k]/max(cyc[n][k],1):.2f}" for k in keys))
pooled = {k: sum(rows[n]['latency_ns'][k] for n in cyc) / sum(max(cyc[n][k], 1) for n in cyc) for k in keys}
print("ratio, both CPU placements summed: " + ", ".join(f"{k} {pooled[k]:.2f}" for k in keys))
PY
