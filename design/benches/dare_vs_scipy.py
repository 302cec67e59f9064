#!/usr/bin/env python3
"""Side by side: design's DARE (Rust, structure-preserving doubling) against scipy's
solve_discrete_are on the same matrices (design/fixtures/dare_fixtures.json), with the relative
residual ‖AᵀXA − X − AᵀXB(R+BᵀXB)⁻¹BᵀXA + Q‖_F/‖X‖_F of each, and the full default 2DOF schedule.

Run from the workspace root:  python3 design/benches/dare_vs_scipy.py
(builds and runs `cargo bench -p design --bench dare_table`; CARGO_TARGET_DIR is honoured, or
DARE_TABLE_BIN names a built binary). For a fair single-thread comparison set
OPENBLAS_NUM_THREADS=1 (the Rust solver is single-threaded).
"""
import json
import os
import statistics
import subprocess
import time

import numpy as np
import scipy
from scipy.linalg import solve_discrete_are

HERE = os.path.dirname(os.path.abspath(__file__))
FIXTURES = os.path.join(HERE, "..", "fixtures", "dare_fixtures.json")


def residual(a, b, q, r, x):
    s = r + b.T @ x @ b
    res = a.T @ x @ a - x - a.T @ x @ b @ np.linalg.solve(s, b.T @ x @ a) + q
    return float(np.linalg.norm(res) / np.linalg.norm(x))


def scipy_times():
    cases = json.load(open(FIXTURES))["cases"]
    out = {}
    for c in cases:
        if not c["name"].startswith("rig_"):
            continue
        a, b, q, r = (np.array(c[k]) for k in ("a", "b", "q", "r"))
        x = solve_discrete_are(a, b, q, r)
        reps = 50 if a.shape[0] <= 18 else 20
        ts = []
        for _ in range(reps):
            t0 = time.perf_counter()
            solve_discrete_are(a, b, q, r)
            ts.append((time.perf_counter() - t0) * 1e6)
        out[c["name"]] = (statistics.median(ts), residual(a, b, q, r, x))
    return out


def rust_times():
    # DARE_TABLE_BIN: an already built bench binary (target/release/deps/dare_table-*), to skip cargo.
    prebuilt = os.environ.get("DARE_TABLE_BIN")
    cmd = [prebuilt, "--bench"] if prebuilt else ["cargo", "bench", "-q", "-p", "design", "--bench", "dare_table"]
    text = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return [json.loads(line) for line in text.splitlines() if line.startswith("{")]


def main():
    sp = scipy_times()
    rs = rust_times()
    print(f"scipy {scipy.__version__}, numpy {np.__version__}")
    print(f"{'case':>10} {'n':>3} {'rust µs':>10} {'scipy µs':>10} {'ratio':>7} {'rust res':>10} {'scipy res':>10}")
    for r in rs:
        if r["name"] in sp:
            st, sres = sp[r["name"]]
            print(f"{r['name']:>10} {r['n']:>3} {r['time_us']:>10.1f} {st:>10.1f} {st / r['time_us']:>6.1f}x "
                  f"{r['residual']:>10.2e} {sres:>10.2e}")
        else:
            print(f"{r['name']}: {r.get('points')} points, {r.get('checked')} closed loops certified, "
                  f"{r['time_us'] / 1e6:.3f} s")


if __name__ == "__main__":
    main()
