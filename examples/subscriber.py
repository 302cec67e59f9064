#!/usr/bin/env python3
"""Subscribe to a flexarm rig's telemetry from Python (iceoryx2, zero copy).

    pip install -r examples/requirements.txt
    python3 examples/subscriber.py --rig rig1dof-horizontal --count 1000

Prints one line per sample (seq, time, state, first measurements and inputs) and, at the end,
a summary; with --json a single JSON object instead. Samples lost by this subscriber show as
gaps in seq. The layout is python/flexarm/wire.py, generated like include/flexarm_telemetry.h (docs/telemetry.md); the daemon
creates the service, this script only opens it, waiting up to --timeout seconds for it.
It looks for the daemon's iceoryx2 files where the daemon keeps them: --iceoryx2-root, else
$FLEXARM_IOX2_ROOT (the systemd units set /run/flexarm/iceoryx2), else iceoryx2's default.
"""

import argparse
import json
import os
import sys
import time

import iceoryx2 as iox2

# The wire types come from the flexarm package (python/flexarm/wire.py, generated from the Rust
# structs); an installed package wins, else the repository's copy beside this script.
try:
    from flexarm import wire
except ImportError:
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))
    from flexarm import wire


def decode(s: "wire.Sample") -> dict:
    """The meaningful entries of a sample as plain Python values."""
    n_j = min(s.n_j, wire.MAX_J)
    return {
        "version": s.version,
        "seq": s.seq,
        "t": s.t_ns / 1e9,
        "state": wire.STATE.get(s.state, s.state),
        "fault": s.fault,
        "wakeup_latency_ns": s.wakeup_latency_ns,
        "compute_ns": s.compute_ns,
        "reference": list(s.reference[:n_j]),
        "y": list(s.y[: min(s.n_y, wire.MAX_Y)]),
        "u": list(s.u[: min(s.n_u, wire.MAX_U)]),
        "x_hat": list(s.x_hat[: min(s.n_x, wire.MAX_X)]),
        "y_c": list(s.y_c[: 2 * n_j]),
        "sched": list(s.sched[: min(s.n_s, wire.MAX_S)]),
        "payload_est": s.payload_est,
        "payload_conf": s.payload_conf,
    }


def open_service(node, rig: str, timeout: float):
    """Opens flexarm/<rig>/telemetry, retrying until the daemon has created it."""
    name = iox2.ServiceName.new(f"flexarm/{rig}/telemetry")
    deadline = time.monotonic() + timeout
    while True:
        try:
            return node.service_builder(name).publish_subscribe(wire.Sample).open()
        except Exception as e:  # the service does not exist yet
            if time.monotonic() > deadline:
                raise SystemExit(f"subscriber.py: flexarm/{rig}/telemetry not available after {timeout} s: {e}")
            time.sleep(0.01)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rig", required=True, help="rig name (services flexarm/<rig>/...)")
    ap.add_argument("--count", type=int, default=0, help="stop after N samples (0: run until Ctrl-C)")
    ap.add_argument("--timeout", type=float, default=10.0, help="give up after S seconds without the count")
    ap.add_argument("--json", action="store_true", help="print one JSON summary instead of lines")
    ap.add_argument("--stall", type=float, default=0.0,
                    help="connect, then never read for S seconds (a stalled subscriber, for load tests)")
    ap.add_argument("--iceoryx2-root", default=os.environ.get("FLEXARM_IOX2_ROOT") or None,
                    help="the daemon's iceoryx2 root directory (default: $FLEXARM_IOX2_ROOT, "
                         "else iceoryx2's own, /tmp/iceoryx2)")
    args = ap.parse_args()

    iox2.set_log_level_from_env_or(iox2.LogLevel.Warn)
    builder = iox2.NodeBuilder.new()
    if args.iceoryx2_root:
        # The same root as rtd and rtd-log (rtd::telemetry::root): a fresh config, not the global.
        config = iox2.config.default()
        config.global_cfg.root_path = iox2.Path.new(args.iceoryx2_root.rstrip("/") + "/")
        builder = builder.config(config)
    node = builder.create(iox2.ServiceType.Ipc)
    service = open_service(node, args.rig, args.timeout)
    subscriber = service.subscriber_builder().create()
    if args.stall > 0:
        time.sleep(args.stall)
        return 0

    received, lost, first, last, kept = 0, 0, None, None, []
    deadline = time.monotonic() + args.timeout
    try:
        while (args.count == 0 or received < args.count) and time.monotonic() < deadline:
            sample = subscriber.receive()
            if sample is None:
                node.wait(iox2.Duration.from_millis(1))
                continue
            s = sample.payload().contents
            d = decode(s)
            if last is not None and s.seq > last + 1:
                lost += s.seq - last - 1
            first = s.seq if first is None else first
            last = s.seq
            received += 1
            if len(kept) < 5:
                kept.append(d)
            if not args.json:
                print(f"seq {d['seq']} t {d['t']:.4f} s {d['state']} y {d['y'][:3]} u {d['u']}")
    except iox2.NodeWaitFailure:
        pass  # Ctrl-C / SIGTERM
    summary = {"received": received, "lost": lost, "first_seq": first, "last_seq": last, "samples": kept}
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"{received} samples, {lost} lost, seq {first}..{last}", file=sys.stderr)
    return 0 if args.count == 0 or received >= args.count else 1


if __name__ == "__main__":
    sys.exit(main())
