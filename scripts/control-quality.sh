#!/usr/bin/env bash
# The control-quality table of docs/feedforward.md, in one command: for each shipped rig, its shipped design
# with today's law (static map), LQG + input shaping (ZVD) and LQG + model feedforward, on the
# nonlinear plant with one mode more than the design model, sensor noise on, the true payload at
# the nominal and 20 % above it (the controller starts at the nominal, estimator on), a 0.5 rad
# r2r move of every joint at once in 0.5 s or the shortest duration the rig's rate limits allow
# (and on 2DOF rigs the shoulder's alone, the elbow told to hold).
#
#   scripts/control-quality.sh [OUT_DIR]      (default: target/control-quality; prints Markdown)
#
# Judged by `design evaluate --rig` on the plant's true tips.
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-target/control-quality}"
mkdir -p "$out"
cargo build --release -q -p design
design=target/release/design

rows=()
for pair in rig1dof-horizontal:design-1dof rig1dof-vertical:design-1dof-vertical \
  rig2dof-horizontal:design-2dof rig2dof-vertical:design-2dof-vertical; do
  rig="${pair%%:*}"
  des="${pair##*:}"
  "$design" synth "configs/$rig.toml" --design "configs/$des.toml" -o "$out/$rig.bin" >/dev/null
  # Nominal payload, design modes, and the shortest r2r duration ≥ 0.5 s within every joint's
  # rate limit (peak velocity 35/16 · D / T), rounded up to 10 ms.
  read -r nominal modes joints duration < <(python3 - "configs/$rig.toml" <<'EOF'
import math, sys, tomllib
rig = tomllib.load(open(sys.argv[1], "rb"))
nominal = rig["payload"]["nominal"]
if isinstance(nominal, str):  # a name in the parameter database
    nominal = tomllib.load(open("configs/params.toml", "rb"))["payloads"][nominal]["mass"]
rates = rig["safety"]["rate_max"]
rates = rates if isinstance(rates, list) else [rates]
joints = len(rig["joints"]) if "joints" in rig else len(rates)
d = max([0.5] + [35 / 16 * 0.5 / r for r in rates])
print(nominal, rig["fidelity"]["modes_per_link"], joints, math.ceil(d * 100 - 1e-9) / 100)
EOF
)
  one="r2r:0.5,$duration@0.5"
  ref="$one"
  [ "$joints" = 2 ] && ref="$one|$one"
  for law in static zvd model; do
    cases="nominal heavy"
    [ "$joints" = 2 ] && cases="nominal heavy elbow-holds"
    for case in $cases; do
      payload="$nominal"
      [ "$case" = heavy ] && payload=$(python3 -c "print(1.2 * $nominal)")
      this_ref="$ref"
      [ "$case" = elbow-holds ] && this_ref="$one|hold"
      run="$out/$rig-$law-$case.csv"
      "$design" simulate "configs/$rig.toml" --controller "$out/$rig.bin" --reference "$this_ref" \
        --duration 3 --plant-modes $((modes + 1)) --plant-payload "$payload" \
        --feedforward "$law" -o "$run" >/dev/null
      "$design" evaluate "$run" --rig "configs/$rig.toml" --json >"$run.json" || true
      rows+=("$rig|$law|$case|$payload|$duration|$run.json")
    done
  done
done

python3 - "${rows[@]}" <<'EOF'
import json, sys
print("| rig | law | case, true payload kg | move | peak tracking error mrad | overshoot % | ±1 % from arrival + s | residual strain σ (worst gauge) | held joint | peak u V |")
print("|---|---|---|---|---|---|---|---|---|---|")
for row in sys.argv[1:]:
    rig, law, case, payload, duration, path = row.split("|")
    d = json.load(open(path))
    m = d["metrics"]
    def worst(key, scale=1.0):
        v = [j["worst_move"][key] for j in m["joints"] if j.get("worst_move")]
        v = [x for x in v if x is not None]
        return " / ".join(f"{x * scale:.2f}" for x in v) if v else "–"
    sig = [s["residual_sigma"] for s in m["strains"] if s.get("residual_sigma") is not None]
    u = [i["peak_abs_v"] for i in m["inputs"]]
    holds = [j["hold"] for j in m["joints"] if j.get("hold")]
    hold = " / ".join(f"{h['excursion_rad'] * 1e3:.2f} mrad" for h in holds) if holds else "–"
    print(f"| {rig} | {law} | {case} {float(payload):.3f} | {duration} s | {worst('peak_tracking_error_rad', 1e3)} | "
          f"{worst('overshoot_pct')} | {worst('settle_1pct_after_arrival_s')} | "
          f"{max(sig):.2f} | {hold} | {' / '.join(f'{x:.2f}' for x in u)} |")
EOF
