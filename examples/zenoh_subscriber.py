#!/usr/bin/env python3
"""Subscribe to a flexarm rig's telemetry from another machine (zenoh, via rtd-bridge).

    pip install -r examples/requirements.txt
    python3 examples/zenoh_subscriber.py --rig rig1dof-horizontal --connect tcp/10.0.0.2:7447

Asks the bridge for the rig's schema (flexarm/<rig>/schema, a queryable: a late subscriber still
gets it), then prints one line per sample of flexarm/<rig>/telemetry, whose payload is the
daemon's own 816-byte sample (include/flexarm_telemetry.h; the layout of subscriber.py, which
this script reuses). Gaps in seq are samples the network lost. With --json, one JSON object at
the end instead.
"""

import argparse
import json
import sys
import time

import zenoh

from subscriber import Sample


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rig", required=True)
    p.add_argument("--connect", action="append", default=[], help="zenoh endpoint, repeatable")
    p.add_argument("--count", type=int, default=1000, help="samples to receive")
    p.add_argument("--timeout", type=float, default=30.0, help="seconds to wait in all")
    p.add_argument("--json", action="store_true")
    a = p.parse_args()

    conf = zenoh.Config()
    if a.connect:
        conf.insert_json5("connect/endpoints", json.dumps(a.connect))
        conf.insert_json5("scouting/multicast/enabled", "false")
    session = zenoh.open(conf)
    base = f"flexarm/{a.rig}"
    schema = None
    for reply in session.get(f"{base}/schema"):
        if reply.ok is not None:
            schema = reply.ok.payload.to_string()
    sub = session.declare_subscriber(f"{base}/telemetry")
    got, lost, last = 0, 0, None
    deadline = time.monotonic() + a.timeout
    while got < a.count and time.monotonic() < deadline:
        z = sub.try_recv()
        if z is None:
            time.sleep(0.001)
            continue
        raw = bytes(z.payload.to_bytes())
        if len(raw) != 816:
            print(f"skipping a payload of {len(raw)} bytes", file=sys.stderr)
            continue
        s = Sample.from_buffer_copy(raw).decode()
        if last is not None and s["seq"] > last + 1:
            lost += s["seq"] - last - 1
        last = s["seq"]
        got += 1
        if not a.json:
            print(f"{s['seq']:>8} {s['t']:10.4f} {s['state']:>8} y={s['y'][:3]} u={s['u']}")
    summary = {"rig": a.rig, "samples": got, "lost": lost, "schema": schema}
    print(json.dumps(summary) if a.json else f"{got} samples, {lost} lost; schema: {schema!r:.80}")
    session.close()
    return 0 if got > 0 else 1


if __name__ == "__main__":
    sys.exit(main())
