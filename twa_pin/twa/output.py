"""The files of a result: ``joints.csv`` and ``metrics.json``, written atomically through
:mod:`twa_pin.files`. An existing output folder is not written into without ``force``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .. import files
from ..errors import FileFormatError, InputError, OutputExistsError, quote_name
from ..files import atomic_write_text
from .result import Result


def prepare_out_dir(path: str | Path, force: bool = False) -> Path:
    """Create the output folder; refuse a non-empty existing one unless ``force``.

    Raises:
        OutputExistsError: the folder exists and holds files, and ``force`` is false.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise OutputExistsError(f"output {path} exists and is not a folder")
    if path.is_dir() and any(path.iterdir()) and not force:
        raise OutputExistsError(f"output folder {path} exists and is not empty (use --force)")
    path.mkdir(parents=True, exist_ok=True)
    return path


def _csv_chunks(result: Result, rows_per_chunk: int = 5_000):
    """:func:`joints_csv` in pieces of ``rows_per_chunk`` rows (the header first)."""
    n = result.q.shape[1]
    yield "t," + ",".join(f"q{i + 1}" for i in range(n)) + "\n"
    for start in range(0, len(result), rows_per_chunk):
        stop = start + rows_per_chunk
        block = np.column_stack([result.t[start:stop], result.q[start:stop]])
        row_fmt = ",".join(["%r"] * block.shape[1]) + "\n"  # %r of a float is its repr
        yield (row_fmt * len(block)) % tuple(block.ravel().tolist())


def joints_csv(result: Result) -> str:
    """The trajectory as CSV text: header ``t,q1,…,qn``, time [s], joints [rad] / [m]
    (shortest round-trip ``repr`` of each float)."""
    return "".join(_csv_chunks(result))


def read_joints_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """``(t, q)`` from a ``joints.csv`` written by ``solve`` (header ``t,q1,…,qn``): time [s],
    joints [rad] / [m]; read through the bounded reader (regular file, size cap)."""
    path = Path(path)
    from ..files import read_bounded
    from ..paths.pathio import MAX_BYTES

    def error(why: str):
        if why == "no such file":
            return InputError(f"{quote_name(path)}: no such file (run `twa-pin solve … --out DIR`)")
        return FileFormatError(path, None, why)

    raw = read_bounded(path, MAX_BYTES, error=error)
    try:
        lines = raw.decode("utf-8").splitlines()
    except UnicodeDecodeError as exc:
        raise FileFormatError(path, raw[: exc.start].count(b"\n") + 1, "not UTF-8") from None
    if not lines or not lines[0].startswith("t,q1"):
        raise FileFormatError(path, 1, "expected the header 't,q1,…,qn'")
    width = len(lines[0].split(","))
    rows = []
    for lineno, line in enumerate(lines[1:], start=2):
        cells = line.split(",")
        if len(cells) != width:
            raise FileFormatError(path, lineno, f"{len(cells)} values, the header has {width}")
        try:
            rows.append([float(c) for c in cells])
        except ValueError:
            raise FileFormatError(path, lineno, "not a number") from None
    data = np.array(rows, dtype=float).reshape(-1, width)
    if not np.all(np.isfinite(data)):
        raise FileFormatError(path, None, "non-finite values")
    return data[:, 0], data[:, 1:]


def write_joints_csv(path: str | Path, result: Result) -> Path:
    """Write :func:`joints_csv` atomically, streamed chunk by chunk (a million points never
    exist as one string)."""
    return files.atomic_write_chunks(path, _csv_chunks(result))


def write_json(path: str | Path, obj) -> Path:
    """Write ``obj`` as indented JSON atomically (keys sorted, so reruns diff cleanly)."""
    return atomic_write_text(path, json.dumps(obj, indent=2, sort_keys=True) + "\n")


def write_result(
    out_dir: str | Path, result: Result, extra: dict | None = None, speed_limit=None
) -> list[Path]:
    """``joints.csv`` and ``metrics.json`` of a result into ``out_dir`` (which must exist).

    ``speed_limit`` [rad/s] (scalar or ``(n,)``) is passed to :meth:`Result.metrics`, which
    then reports ``within_speed_limits``.
    """
    out_dir = Path(out_dir)
    metrics = result.metrics(speed_limit=speed_limit)
    if extra:
        metrics.update(extra)
    return [
        write_joints_csv(out_dir / "joints.csv", result),
        write_json(out_dir / "metrics.json", metrics),
    ]
