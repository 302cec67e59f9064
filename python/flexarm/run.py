"""Run files (`design simulate -o run.csv`, `rtd-log -o run.csv`) as pandas DataFrames.

A run file's header cells are `name [unit]` (ctl/src/run/mod.rs has the columns and their
meaning). `read_run` names the columns by `name` alone and keeps the units in
`DataFrame.attrs["units"]` ({name: unit}); every number reads back bit for bit, since the writers
use shortest round-trip formatting. A last row cut short (a logger killed mid-line) is left out,
as `design evaluate` does, with a warning.
"""

import io
import json
import re
import warnings

import pandas as pd

_CELL = re.compile(r"^(?P<name>.*?) \[(?P<unit>[^\[\]]*)\]$")


def split_header_cell(cell: str):
    """`"yc_tip1 [rad]"` → `("yc_tip1", "rad")`; a cell without a unit → `(cell, "")`."""
    m = _CELL.match(cell.strip())
    return (m["name"], m["unit"]) if m else (cell.strip(), "")


def read_run(path) -> pd.DataFrame:
    """The run at `path`: one column per signal, `t` first, units in `attrs["units"]`."""
    with open(path, "rb") as f:
        data = f.read()
    if data and not data.endswith(b"\n"):
        cut = data.rfind(b"\n") + 1
        warnings.warn(f"{path}: the last line ({len(data) - cut} bytes) has no end of line: left out")
        data = data[:cut]
    text = data.decode("utf-8")
    header = text.split("\n", 1)[0]
    cells = [split_header_cell(c) for c in header.split(",")]
    names = [n for n, _ in cells]
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise ValueError(f"{path}: duplicate columns {dupes}")
    frame = pd.read_csv(io.StringIO(text), header=0, names=names, float_precision="round_trip")
    frame.attrs["units"] = dict(cells)
    frame.attrs["path"] = str(path)
    return frame


def read_events(path) -> pd.DataFrame:
    """The events beside a run (`run.events.jsonl`: one JSON object per line, see
    docs/telemetry.md), as a DataFrame with columns seq, kind, kind_code, state, fault,
    command_id, reason."""
    with open(path, encoding="utf-8") as f:
        rows = [json.loads(line) for line in f if line.strip()]
    columns = ["seq", "kind", "kind_code", "state", "fault", "command_id", "reason"]
    return pd.DataFrame(rows, columns=columns)
