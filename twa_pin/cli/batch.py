"""``twa-pin batch FILE --out DIR``: run a JSON list of jobs (:mod:`twa_pin.batch`).

FILE is JSON: a list of jobs, or ``{"defaults": {...}, "jobs": [...]}`` where each job's keys
override the defaults (``settings`` and ``params`` are merged key by key). A bad job spec is
reported as ``FILE:LINE: job N: ...`` (the line where that job starts) before anything runs.
Writes ``DIR/batch.csv`` (and ``batch.parquet`` with pyarrow). Exit status 0 when every job
succeeded, 1 when some failed (their rows say why), 2 for a bad file or option.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

from ..errors import FileFormatError, InputError

EXIT_SOME_FAILED = 1


def _job_lines(text: str, start: int) -> list[int]:
    """1-based line of each element of the JSON array whose ``[`` is at ``start``."""
    dec = json.JSONDecoder()
    lines = []
    i = start + 1
    n = len(text)
    while i < n:
        while i < n and text[i] in " \t\r\n,":
            i += 1
        if i >= n or text[i] == "]":
            break
        lines.append(text.count("\n", 0, i) + 1)
        try:
            _, i = dec.raw_decode(text, i)
        except json.JSONDecodeError:
            break
    return lines


def _merge(defaults: dict, job: dict) -> dict:
    out = {**defaults, **job}
    for key in ("settings", "params"):
        if isinstance(defaults.get(key), dict) and isinstance(job.get(key), dict):
            out[key] = {**defaults[key], **job[key]}
    return out


def load_jobs(file: str | Path) -> list:
    """Checked :class:`twa_pin.batch.Job` objects of a batch file.

    Raises:
        FileFormatError: not JSON, wrong layout, or a bad job (with the job's line).
    """
    from ..batch import as_job
    from ..files import MAX_BATCH_BYTES, parse_json, read_bounded

    path = Path(file)
    raw = read_bounded(path, MAX_BATCH_BYTES, error=lambda why: FileFormatError(path, None, why))
    data, text = parse_json(raw, str(path))  # one-line errors: UTF-8, depth, huge integers
    defaults: dict = {}
    if isinstance(data, list):
        jobs = data
        m = re.search(r"\[", text)
        lines = _job_lines(text, m.start()) if m else []
    elif isinstance(data, dict):
        extra = sorted(set(data) - {"defaults", "jobs"})
        if extra or "jobs" not in data:
            raise FileFormatError(
                path, None, 'expected a list of jobs or {"defaults": {...}, "jobs": [...]}'
            )
        defaults = data.get("defaults") or {}
        jobs = data["jobs"]
        if not isinstance(defaults, dict):
            raise FileFormatError(path, None, "'defaults' must be an object", "defaults")
        if not isinstance(jobs, list):
            raise FileFormatError(path, None, "'jobs' must be a list", "jobs")
        m = re.search(r'"jobs"\s*:\s*\[', text)
        lines = _job_lines(text, m.end() - 1) if m else []
    else:
        raise FileFormatError(path, None, "expected a list of jobs or an object with 'jobs'")
    if not jobs:
        raise FileFormatError(path, None, "the batch has no jobs")
    out = []
    for i, spec in enumerate(jobs):
        line = lines[i] if i < len(lines) and len(lines) == len(jobs) else None
        if not isinstance(spec, dict):
            raise FileFormatError(path, line, f"job {i}: a job is an object of keys")
        try:
            out.append(as_job(_merge(defaults, spec), i))
        except InputError as exc:
            raise FileFormatError(path, line, str(exc)) from None
    return out


def cmd_batch(args) -> int:
    from ..batch import run_batch
    from ..errors import Interrupted
    from ..rundir import RunDir, held_signals
    from .common import Phases

    phases = Phases(getattr(args, "verbose", False))
    with phases("reading the jobs"):
        jobs = load_jobs(args.file)
    with RunDir(args.out, args.force, "batch") as run:
        try:
            with phases("running the jobs (this process's CPU: the workers' is not counted)"):
                res = run_batch(
                    jobs,
                    scheduler=args.scheduler,
                    workers=args.workers,
                    progress=not args.quiet,
                )
        except Interrupted as exc:  # workers stopped; the rows finished so far are kept
            if exc.partial is not None and exc.partial.rows:
                with held_signals():
                    exc.partial.write(run.path)
                    files = run.commit()
                print(
                    f"twa-pin batch: interrupted; {len(exc.partial.rows)} of {len(jobs)} jobs "
                    f"finished, written to {', '.join(map(str, files))}",
                    flush=True,
                )
            raise
        with held_signals():
            res.write(run.path)
            files = run.commit()
    print(
        f"twa-pin batch: {len(res.rows)} jobs, {len(res.rows) - res.failed} ok, "
        f"{res.failed} failed, {res.wall_time:.2f} s wall for the jobs",
        flush=True,
    )
    for r in res.rows:
        if r["status"] != "ok":
            print(f"  job {r['job']} ({r.get('name')}): {r['error_type']}: {r['error']}")
    for f in files:
        print(f"wrote {f}")
    phases.summary()
    return EXIT_SOME_FAILED if res.failed else 0


def register(subparsers) -> None:
    """Add ``batch`` to the ``twa-pin`` subcommands."""
    from .common import add_progress_options

    p = subparsers.add_parser("batch", help="run a JSON file of jobs (local processes or Dask)")
    p.add_argument("file", help='JSON: a list of jobs or {"defaults": {...}, "jobs": [...]}')
    p.add_argument("--scheduler", help="Dask scheduler address (tcp://host:8786)")
    p.add_argument("--workers", type=int, help="local worker processes [CPU count]")
    p.add_argument("--out", required=True, help="output folder (batch.csv)")
    p.add_argument("--force", action="store_true", help="write into a non-empty output folder")
    add_progress_options(p, no_progress_alias=True, quiet_help="no progress bar")
    p.set_defaults(func=cmd_batch)
