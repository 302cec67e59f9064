"""flexarm for Python: run files as pandas DataFrames with their units, and the telemetry wire
types (`flexarm.wire`, ctypes, generated from the Rust structs) for iceoryx2 subscribers.

    import flexarm
    run = flexarm.read_run("run.csv")          # columns without units; run.attrs["units"]
    run.plot(x="t", y=["ref_theta1", "yc_tip1"])
    events = flexarm.read_events("run.events.jsonl")

`flexarm.wire` needs only the standard library; `read_run` and `read_events` need pandas.
"""

__all__ = ["read_run", "read_events", "split_header_cell", "wire"]


def __getattr__(name):
    # pandas is imported only when a run is read, so that `import flexarm.wire` works without it.
    if name in ("read_run", "read_events", "split_header_cell"):
        from . import run

        return getattr(run, name)
    raise AttributeError(f"module 'flexarm' has no attribute {name!r}")
