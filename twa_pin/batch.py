"""Batch runs: many (robot, tool, path, method, weights) jobs, in local processes or on Dask.

A job is a :class:`Job` or a dict with the same keys:

==================  ============================================================================
key                 meaning
==================  ============================================================================
``name``            label of the job's row (default ``job<index>``)
``scenario``        a thesis scenario (:data:`twa_pin.scenarios.SCENARIOS`) — or
``path``            a tool-path file (CSV ``x,y,z,i,j,k[,t]`` or APT/CL), with optional
                    ``part_frame`` (``[x, y, z, roll, pitch, yaw]`` [m, rad], or text as
                    ``--part-frame`` takes it: ``"1.1 0 300mm 0 0 90deg"``) and ``speed`` [m/s]
``params``          keyword parameters of the scenario generator (``{"samples": 500}``)
``robot``           catalogue name or URDF/DH file (default: the scenario's robot)
``tool``            flange → tool ``[x, y, z, roll, pitch, yaw]`` [m, rad], or text as ``--tool``
                    takes it: a catalogue torch (``"torch22"``) or ``"0 0 150mm 0 0 90deg"``
                    (default: the scenario's tool)
``method``          line-9 method (default ``twa``)
``w``, ``k``        joint-limit / singularity weights, scalar or ``(n,)`` (default: the
                    scenario's ``w``, ``k`` and ``q_ref``, as ``twa-pin solve`` applies them)
``q0``              start posture ``(n,)`` [rad] (default: the scenario's, else chosen)
``settings``        other :class:`twa_pin.twa.follow.Settings` overrides (``{"max_iter": 80}``)
==================  ============================================================================

:func:`run_batch` runs the jobs in local processes (``ProcessPoolExecutor``, spawn context) or,
given ``scheduler``, on a Dask cluster (``dask.distributed.Client(scheduler)``; Dask is the
optional ``dev``/``dask`` extra, imported only then). Each job gives one row of the table
(:class:`BatchResult`): its inputs, ``status`` (``ok`` or ``error``), the metrics of
:meth:`twa_pin.twa.result.Result.metrics` and, for a failed job, ``error_type`` and a one-line
``error``: a failure never loses the other jobs.
"""

from __future__ import annotations

import math
import os
import signal
import sys
import time
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .errors import InputError, Interrupted

#: Columns every row has, in this order (then the metrics).
BASE_COLUMNS = (
    "job",
    "name",
    "robot",
    "scenario",
    "path",
    "method",
    "status",
    "error_type",
    "error",
    "points",
    "time_s",
)


@dataclass
class Job:
    """One run of :func:`twa_pin.twa.follow.follow_path` (keys: see the module docstring)."""

    name: str | None = None
    scenario: str | None = None
    params: dict = field(default_factory=dict)
    path: str | None = None
    part_frame: list | str | None = None
    speed: float | None = None
    robot: str | None = None
    tool: list | str | None = None
    method: str = "twa"
    w: Any = None
    k: Any = None
    q0: list | None = None
    settings: dict = field(default_factory=dict)


JOB_KEYS = tuple(f.name for f in fields(Job))


def as_job(spec: Job | Mapping, index: int = 0) -> Job:
    """A checked :class:`Job` from a dict or a Job.

    Raises:
        InputError: unknown key, wrong type, neither/both of ``scenario`` and ``path``,
            unknown method or scenario (the message names the job and the key).
    """
    from .scenarios import SCENARIOS
    from .twa.settings import Settings
    from .twa.solvers import method_names

    if isinstance(spec, Job):
        spec = asdict(spec)
    if not isinstance(spec, Mapping):
        raise InputError(f"job {index}: a job is an object of keys, got {type(spec).__name__}")
    unknown = sorted(set(spec) - set(JOB_KEYS))
    if unknown:
        raise InputError(
            f"job {index}: unknown key(s) {', '.join(map(repr, unknown))}; "
            f"known: {', '.join(JOB_KEYS)}"
        )
    job = Job(**{k: v for k, v in spec.items() if v is not None or k in ("w", "k")})
    _check_types(job, index)
    if (job.scenario is None) == (job.path is None):
        raise InputError(f"job {index}: give exactly one of 'scenario' and 'path'")
    if job.scenario is not None and job.scenario not in SCENARIOS:
        raise InputError(
            f"job {index}: key 'scenario': unknown scenario {job.scenario!r}; "
            f"known: {', '.join(sorted(SCENARIOS))}"
        )
    if job.path is not None and job.robot is None:
        raise InputError(f"job {index}: key 'robot' is needed with a path file")
    if job.method not in method_names():
        raise InputError(
            f"job {index}: key 'method': unknown method {job.method!r}; "
            f"known: {', '.join(method_names())}"
        )
    for key in ("params", "settings"):
        if not isinstance(getattr(job, key), Mapping):
            raise InputError(f"job {index}: key {key!r} must be an object")
    known_settings = {f.name for f in fields(Settings)}
    bad = sorted(set(job.settings) - known_settings)
    if bad:
        raise InputError(
            f"job {index}: key 'settings': unknown setting(s) {', '.join(map(repr, bad))}"
        )
    clash = sorted(set(job.settings) & {"method", "w", "k"})
    if clash:
        raise InputError(f"job {index}: give {', '.join(clash)} as job keys, not in 'settings'")
    if job.name is None:
        job.name = f"job{index}"
    return job


def _is_number(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _check_types(job: Job, index: int) -> None:
    """Each key of a job has the JSON type the module docstring gives it."""
    for key in ("name", "scenario", "path", "robot", "method"):
        v = getattr(job, key)
        if v is not None and not isinstance(v, str):
            raise InputError(f"job {index}: key {key!r} must be a string, got {type(v).__name__}")
    for key in ("part_frame", "tool", "q0"):
        v = getattr(job, key)
        if isinstance(v, str) and key != "q0":
            continue  # pose text or a tool name: parsed with the job (_job_inputs)
        if v is not None and not (isinstance(v, list | tuple | np.ndarray) and all(
            _is_number(x) for x in np.asarray(v, dtype=object).ravel()
        )):  # fmt: skip
            raise InputError(f"job {index}: key {key!r} must be a list of finite numbers")
    for key in ("w", "k"):
        v = getattr(job, key)
        ok = (
            v is None
            or _is_number(v)
            or (
                isinstance(v, list | tuple | np.ndarray)
                and all(_is_number(x) for x in np.asarray(v, dtype=object).ravel())
            )
        )
        if not ok:
            raise InputError(f"job {index}: key {key!r} must be a number or a list of numbers")
    if job.speed is not None and not _is_number(job.speed):
        raise InputError(f"job {index}: key 'speed' must be a finite number [m/s]")


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def run_job(job: Job | Mapping, index: int = 0) -> dict:
    """Run one job; returns its row (never raises: a failure is the row's ``error``)."""
    t0 = time.perf_counter()
    row: dict[str, Any] = {"job": index, "status": "ok", "error_type": "", "error": ""}
    try:
        job = as_job(job, index)
        row.update(
            name=job.name,
            scenario=job.scenario or "",
            path=job.path or "",
            method=job.method,
        )
        robot, path, q0, overrides = _inputs(job)
        row.update(robot=robot.name, points=len(path))
        from .twa.follow import follow_path

        result = follow_path(robot, path, q0, **overrides)
        for key, value in result.metrics().items():
            if isinstance(value, bool | int | float | str | np.integer | np.floating):
                row[key] = value.item() if isinstance(value, np.generic) else value
    except Exception as exc:  # every failure becomes the row's error, the batch goes on
        row.update(status="error", error_type=type(exc).__name__, error=_one_line(exc))
    row["time_s"] = time.perf_counter() - t0
    return row


def _inputs(job: Job):
    """Robot, path, q0 and the follow_path overrides of a checked job."""
    from .model.robot import load_robot
    from .paths.units import parse_pose

    scenario = None
    if job.scenario is not None:
        from .scenarios import get_scenario

        scenario = get_scenario(job.scenario, **job.params)
        path = scenario.full_path()
    else:
        from .model.frames import parse_xyzrpy
        from .paths.pathio import load_path

        part = None
        if isinstance(job.part_frame, str):
            part = parse_pose(job.part_frame, "part_frame")
        elif job.part_frame is not None:
            part = parse_xyzrpy(" ".join(str(float(v)) for v in job.part_frame))
        path = load_path(job.path, part_frame=part, speed=job.speed)
    robot_name = job.robot or scenario.robot
    tool = job.tool if job.tool is not None else (scenario.tool if scenario else None)
    if isinstance(tool, str):  # as --tool: a catalogue torch, else pose text with units
        from .scenarios import named_tool

        named = named_tool(tool, robot_name)
        tool = parse_pose(tool, "tool") if named is None else named
    elif tool is not None and not isinstance(tool, np.ndarray):
        tool = np.asarray(tool, dtype=float)
    robot = load_robot(robot_name, tool=tool)
    overrides = dict(job.settings)
    if scenario is not None and job.robot is None:
        # the scenario's own limits and weights, as `twa-pin solve --scenario` applies them
        robot = robot.with_limits(scenario.joint_limits)
        overrides = {**scenario.follow_options(), **overrides}
    overrides["method"] = job.method
    if job.w is not None:
        overrides["w"] = job.w
    if job.k is not None:
        overrides["k"] = job.k
    q0 = job.q0 if job.q0 is not None else (scenario.q0 if scenario else None)
    return robot, path, q0, overrides


class BatchResult(NamedTuple):
    """The rows of a batch.

    Attributes:
        rows: one dict per job, in job order.
        table: the same as a ``pandas.DataFrame`` (one row per job).
        wall_time: time of the whole batch [s].
    """

    rows: list[dict]
    table: Any
    wall_time: float

    @property
    def failed(self) -> int:
        """Number of jobs that failed."""
        return sum(r["status"] != "ok" for r in self.rows)

    def write(self, out_dir: str | Path) -> list[Path]:
        """``batch.csv`` (and ``batch.parquet`` when pyarrow is installed) into ``out_dir``."""
        from .files import atomic_write_bytes, atomic_write_text

        out_dir = Path(out_dir)
        files = [atomic_write_text(out_dir / "batch.csv", self.table.to_csv(index=False))]
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            return files
        import io

        buf = io.BytesIO()
        self.table.to_parquet(buf, index=False)
        files.append(atomic_write_bytes(out_dir / "batch.parquet", buf.getvalue()))
        return files


def _table(rows: list[dict]):
    try:
        import pandas as pd
    except ImportError:
        raise InputError("batch tables need pandas (pip install pandas)") from None

    extra = []
    for r in rows:
        extra += [k for k in r if k not in BASE_COLUMNS and k not in extra]
    return pd.DataFrame(rows, columns=[*BASE_COLUMNS, *extra])


def run_batch(
    jobs: Iterable[Job | Mapping],
    *,
    scheduler: str | Any | None = None,
    workers: int | None = None,
    progress: bool = True,
) -> BatchResult:
    """Run ``jobs`` and gather one table.

    Args:
        jobs: :class:`Job` objects or dicts (checked before anything runs).
        scheduler: ``None``: local processes; a Dask scheduler address
            (``"tcp://host:8786"``), a ``dask.distributed.Client`` or a cluster object.
        workers: local processes (default: ``os.cpu_count()``); ignored with ``scheduler``.
        progress: show a tqdm progress bar on stderr.

    Returns:
        A :class:`BatchResult`.

    Raises:
        InputError: a bad job spec (before any job runs), Dask missing for ``scheduler``.
    """
    specs = [asdict(as_job(j, i)) for i, j in enumerate(jobs)]
    t0 = time.perf_counter()
    import sys

    from tqdm import tqdm

    bar = tqdm(
        total=len(specs),
        # kept in a pipe (not a TTY): tests/test_signals.py waits for its "1/4" before it
        # interrupts the workers; `--quiet` turns it off
        disable=not progress,
        desc="twa-pin batch",
        unit="job",
        file=sys.stderr,
    )
    rows: list[dict | None] = [None] * len(specs)
    try:
        if scheduler is None:
            _run_local(specs, workers, rows, bar)
        else:
            _run_dask(specs, scheduler, rows, bar)
    except KeyboardInterrupt as exc:  # Ctrl-C or SIGTERM: the workers are stopped by now
        done = [r for r in rows if r is not None]
        partial = BatchResult(done, _table(done), time.perf_counter() - t0) if done else None
        raise Interrupted(getattr(exc, "signum", signal.SIGINT), partial) from None
    finally:
        bar.close()
    done = [r for r in rows if r is not None]
    return BatchResult(done, _table(done), time.perf_counter() - t0)


def _worker_init() -> None:
    """Set up a local worker: the parent alone handles Ctrl-C (a terminal sends SIGINT to the
    whole process group; the parent then stops the workers), and on Linux the worker gets
    SIGTERM when the parent dies, however it dies."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, signal.SIGTERM, 0, 0, 0)  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):  # pragma: no cover - no prctl
            pass


def _run_local(specs, workers, rows, bar) -> None:
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    if workers is not None and (not isinstance(workers, int) or workers < 1):
        raise InputError(f"workers must be an integer >= 1, got {workers!r}")
    n = min(workers or os.cpu_count() or 1, max(1, len(specs)))
    ctx = multiprocessing.get_context("spawn")  # the same on Linux, macOS and Windows
    pool = ProcessPoolExecutor(max_workers=n, mp_context=ctx, initializer=_worker_init)
    try:
        futures = {pool.submit(run_job, spec, i): i for i, spec in enumerate(specs)}
        for fut in as_completed(futures):
            i = futures[fut]
            try:
                rows[i] = fut.result()
            except Exception as exc:  # a worker that died (run_job itself never raises)
                rows[i] = _lost_row(specs[i], i, exc)
            bar.update(1)
    except BaseException:
        _stop_pool(pool)
        raise
    pool.shutdown(wait=True)


def _stop_pool(pool) -> None:
    """Stop a process pool now: pending jobs cancelled, running workers terminated."""
    # the executor has no public way to end running workers: its process table it is
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        if p.is_alive():
            p.terminate()
    for p in procs:
        p.join(5)
        if p.is_alive():  # pragma: no cover - a worker that ignores SIGTERM
            p.kill()
            p.join(5)


def _run_dask(specs, scheduler, rows, bar) -> None:
    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        raise InputError(
            "a Dask scheduler was given but dask.distributed is not installed "
            "(pip install 'dask[distributed]')"
        ) from None
    own = False
    if isinstance(scheduler, Client):
        client = scheduler
    else:
        address = getattr(scheduler, "scheduler_address", scheduler)
        client = Client(address)
        own = True
    try:
        futures = [
            client.submit(run_job, spec, i, pure=False, key=f"twa-pin-job-{i}-{time.time_ns()}")
            for i, spec in enumerate(specs)
        ]
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for fut in as_completed(futures):
                i = index[fut.key]
                try:
                    rows[i] = fut.result()
                except Exception as exc:  # a lost worker
                    rows[i] = _lost_row(specs[i], i, exc)
                bar.update(1)
        except BaseException:  # Ctrl-C / SIGTERM: the cluster stops the jobs not finished
            client.cancel([f for f in futures if not f.done()])
            raise
    finally:
        if own:
            client.close()


def _lost_row(spec: dict, i: int, exc: BaseException) -> dict:
    return {
        "job": i,
        "name": spec.get("name"),
        "scenario": spec.get("scenario") or "",
        "path": spec.get("path") or "",
        "method": spec.get("method"),
        "status": "error",
        "error_type": type(exc).__name__,
        "error": _one_line(exc),
        "time_s": math.nan,
    }
