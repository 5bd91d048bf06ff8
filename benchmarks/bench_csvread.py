"""Reading a large CSV tool path (issue 14): the numpy fast reader against the line reader.

``python benchmarks/bench_csvread.py [rows]`` writes a plain ``x,y,z,i,j,k`` file of ``rows``
points (default 1e6, ``# units: mm`` header comment, a header row) to a temporary folder and
times ``load_path`` on it — file read, format detection, parsing, timing at a constant speed,
the read report and the ToolPath — best of 3, once with the fast reader and once with it
disabled (the line reader every other file takes). Both give the same ToolPath (checked).
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from harness import best_of  # noqa: E402

import twa_pin.paths.csvpath as csvpath  # noqa: E402
from twa_pin.paths.pathio import load_path  # noqa: E402


def write_big(path: Path, rows: int) -> None:
    s = np.linspace(0.0, 100.0, rows)
    table = np.column_stack(
        [400 + 100 * np.cos(s), 100 * np.sin(s), 300 + 0.01 * s]
        + [0.1 * np.cos(s), 0.1 * np.sin(s), -np.ones(rows)]
    )
    with open(path, "w") as f:
        f.write("# units: mm\nx,y,z,i,j,k\n")
        np.savetxt(f, table, delimiter=",", fmt="%.6f")


def measure(rows: int = 1_000_000, repeat: int = 3) -> list[dict]:
    with tempfile.TemporaryDirectory() as tmp:
        f = Path(tmp) / "big.csv"
        write_big(f, rows)
        size = f.stat().st_size
        fast = load_path(f, speed=0.01)
        t_fast = best_of(lambda: load_path(f, speed=0.01), repeat)
        keep = csvpath._read_csv_fast
        csvpath._read_csv_fast = lambda *a: False
        try:
            slow = load_path(f, speed=0.01)
            t_slow = best_of(lambda: load_path(f, speed=0.01), repeat)
        finally:
            csvpath._read_csv_fast = keep
        assert np.array_equal(fast.p, slow.p) and np.array_equal(fast.t, slow.t)
    return [
        {"reader": "numpy fast reader", "rows": rows, "MB": size / 1e6, "s": t_fast},
        {"reader": "line reader", "rows": rows, "MB": size / 1e6, "s": t_slow},
    ]


if __name__ == "__main__":
    n = int(float(sys.argv[1])) if len(sys.argv) > 1 else 1_000_000
    for row in measure(n):
        print(f"{row['reader']:>18}: {row['rows']} rows ({row['MB']:.1f} MB) in {row['s']:.2f} s")
