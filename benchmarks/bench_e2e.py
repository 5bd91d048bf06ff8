"""End-to-end figures of issue 15 (targets 2, 3 and 6), focused: ``python
benchmarks/bench_e2e.py`` (about a minute) prints them without the rest of ``run.py``.

Every ratio is against ``python -c "import pinocchio, numpy"`` measured in the same run; each
command's figure is the CPU time (user + sys) of the command as a child process (best of
``repeat``, the numba cache warm), peak RSS from ``/usr/bin/time`` (:func:`bench_user.child`).

* **commands**: ``twa-pin --help``; ``solve --scenario m710_saddle_weld`` with and without
  plots, and its phases (``--verbose``: CPU of each phase, the process's remainder is Python
  start-up and imports).
* **start search**: :func:`twa_pin.planning.start_posture.best_start_run` (all candidates,
  the winner's run finished) against one ``follow_path`` of the whole path from the chosen
  start, CPU in this process (:func:`bench_user.start_search`).
* **scale**: ``solve`` of a CSV saddle weld at 1 mm (``--start seed``, all outputs) at two
  sizes with ``--verbose``: each phase's own peak RSS (Linux resets the peak per phase) is
  extrapolated linearly to 1e6 points and the largest is the estimate — a linear fit of the
  whole process's peak would miss a phase (reading the file) whose peak grows faster than the
  others'.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
import bench_user  # noqa: E402

SOLVE = bench_user.SOLVE
_PHASE = re.compile(
    r"^phase (.+?): ([0-9.]+) s CPU .*?, ([0-9.]+) s wall, peak RSS (.+?) ([0-9.]+) MiB$"
)


def verbose_phases(argv: list[str]) -> tuple[dict, dict]:
    """``({phase: (cpu [s], peak RSS [MiB])}, the child's /usr/bin/time row)`` of one run of a
    ``twa-pin`` command with ``--verbose``."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    t0 = time.perf_counter()
    proc = subprocess.run(
        ["/usr/bin/time", "-f", "TWA_TIME %U %S %M", sys.executable, *argv, "--verbose"],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, check=False, text=True,
    )  # fmt: skip
    wall = time.perf_counter() - t0
    if proc.returncode not in (0, 4):
        raise RuntimeError(f"{argv} exited {proc.returncode}: {proc.stderr[-400:]}")
    phases = {}
    for line in proc.stderr.splitlines():
        m = _PHASE.match(line.strip())
        if m:
            phases[m.group(1)] = (float(m.group(2)), float(m.group(5)))
    user, sys_, rss = proc.stderr.rsplit("TWA_TIME", 1)[1].split()[:3]
    row = {"cpu_s": float(user) + float(sys_), "wall_s": wall, "rss_mib": float(rss) / 1024}
    return phases, row


def commands(repeat: int = 3) -> dict:
    """The bare import, ``--help`` and the scenario's solve with / without plots."""
    tmp = Path(tempfile.mkdtemp(prefix="twa_e2e_"))
    cases = bench_user.e2e_cases(tmp)
    bench_user.child(cases["solve --scenario m710_saddle_weld (plots)"])  # warm the numba cache
    out = {}
    for _ in range(repeat):  # interleaved, so a load spike hits every command alike
        for name, argv in cases.items():
            row = bench_user.child(argv)
            if name not in out or row["cpu_s"] < out[name]["cpu_s"]:
                out[name] = row
    bench_user.print_ratios(out)
    phases, _ = verbose_phases([*SOLVE, "--out", str(tmp / "c")])
    out["solve_phases"] = phases
    for name, (cpu, _) in phases.items():
        print(f"    phase {name}: {cpu:.3f} s CPU")
    return out


def scale(sizes=(20_000, 100_000)) -> dict:
    """Per-phase peak RSS and CPU of the CSV saddle solve at ``sizes``, extrapolated to 1e6."""
    tmp = Path(tempfile.mkdtemp(prefix="twa_scale_"))
    runs = []
    for n in sizes:
        f = bench_user._saddle_csv(n, tmp)
        argv = ["-m", "twa_pin.cli", "solve", "--robot", "fanuc_m710ic50", "--tool",
                bench_user.SADDLE_TOOL, "--path", str(f), "--start", "seed", "--w", "0.01",
                "--k", "0.01", "--out", str(tmp / f"o{n}"), "--force"]  # fmt: skip
        phases, row = verbose_phases(argv)
        runs.append((n, phases, row))
        print(
            f"  solve of {n} CSV points (--start seed, all outputs): {row['cpu_s']:.2f} s CPU, "
            f"peak RSS {row['rss_mib']:.0f} MiB; phases (CPU s, own peak MiB): "
            + "; ".join(f"{k.split(' (')[0]} {c:.2f}, {r:.0f}" for k, (c, r) in phases.items())
        )
    (na, pa, ra), (nb, pb, rb) = runs[0], runs[-1]
    span = 1_000_000 - nb
    est = {}
    for name in pb:
        slope = (pb[name][1] - pa[name][1]) / (nb - na)
        est[name] = {"peak_mib": pb[name][1] + slope * span, "bytes_per_point": slope * 2**20}
    worst = max(est, key=lambda k: est[k]["peak_mib"])
    cpu = rb["cpu_s"] + (rb["cpu_s"] - ra["cpu_s"]) / (nb - na) * span
    print(
        f"  extrapolated to 1e6 points: {cpu:.0f} s CPU; peak RSS {est[worst]['peak_mib']:.0f} "
        f"MiB in phase {worst.split(' (')[0]!r} ("
        + "; ".join(
            f"{k.split(' (')[0]} {v['peak_mib']:.0f} MiB, {v['bytes_per_point']:.0f} B/point"
            for k, v in est.items()
        )
        + ")"
    )
    peak = est[worst]["peak_mib"]
    return {"runs": runs, "phases_1e6": est, "peak_1e6_mib": peak, "cpu_1e6_s": cpu}


def measure_all(quick: bool = False) -> dict:
    out = {}
    print("\n== end to end (CPU of the command as a process, numba cache warm) ==")
    out["commands"] = commands(2 if quick else 3)
    print("\n== start posture search ==")
    out["start_search"] = bench_user.start_search(1 if quick else 2)
    print("\n== scale (CSV saddle weld, --start seed, all outputs, per-phase peaks) ==")
    out["scale"] = scale((5_000, 20_000) if quick else (20_000, 100_000))
    return out


if __name__ == "__main__":
    measure_all("--quick" in sys.argv)
