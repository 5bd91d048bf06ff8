"""``twa-pin demo``: the M-710iC/50 saddle weld with a bent torch (scenario
``m710_saddle_weld_torch22``) by RMRC, TWA with the thesis's printed weights (w = k = 0.01,
eq 4.13) and TWA with self-adapted weights (Algorithm 4.1).

The torch's axis is 22° from e₆ and its TCP off joint 6's axis, so the free spin about the
torch reshapes the whole arm (not joint 6 alone). The adapted column says which weights changed,
or that the search found nothing better than the printed ones.
"""

from __future__ import annotations

from .common import say, write_outputs


def register(sub) -> None:
    """Add ``demo`` to the subcommands."""
    p = sub.add_parser("demo", help="the M-710iC/50 saddle weld, bent torch: RMRC vs TWA")
    p.add_argument("--out", default="runs/demo", help="output folder [runs/demo]")
    p.set_defaults(func=cmd_demo)


def demo_table(rows: list[tuple[str, dict]]) -> str:
    """Side-by-side markdown table of metrics dicts (one column per method)."""
    import numpy as np

    def fmt(v, spec):
        return "n/a" if v is None else format(v, spec)

    keys = [
        ("within joint limits", lambda m: "yes" if m["within_limits"] else "NO"),
        ("min distance to limits [rad]", lambda m: fmt(m["min_distance_to_limits"], ".3f")),
        ("joint ranges [rad]", lambda m: " ".join(f"{r:.2f}" for r in m["joint_range"])),
        ("min ω_mom", lambda m: fmt(m["min_omega_mom"], ".4f")),
        ("max ω_cond", lambda m: fmt(m["max_omega_cond"], ".1f")),
        ("max ω_ps", lambda m: fmt(m["max_omega_ps"], ".1f")),
        ("max joint speed [deg/s]", lambda m: fmt(np.degrees(m["max_joint_speed"]), ".1f")),
        ("max position error [m]", lambda m: fmt(m["max_position_error"], ".2e")),
        ("max tilt error [rad]", lambda m: fmt(m["max_tilt_error"], ".2e")),
        ("iterations", lambda m: str(m["iterations"])),
        ("wall time [s]", lambda m: fmt(m["wall_time"], ".3f")),
    ]
    head = "| metric | " + " | ".join(name for name, _ in rows) + " |"
    sep = "|---|" + "---|" * len(rows)
    body = [f"| {k} | " + " | ".join(f(m) for _, m in rows) + " |" for k, f in keys]
    return "\n".join([head, sep, *body])


def adapted_note(w0, k0, w, k, improved: bool) -> str:
    """One line: the weights the self-adaptation changed, or that it found nothing better."""
    import numpy as np

    if not improved:
        return "self-adaptation: no better weights found; twa_adapted reruns the printed ones"
    w0, k0 = np.broadcast_to(w0, np.shape(w)), np.broadcast_to(k0, np.shape(k))
    changed = [
        f"{name}{j + 1} {a:.4g} -> {b:.4g}"
        for name, old, new in (("w", w0, w), ("k", k0, k))
        for j, (a, b) in enumerate(zip(old, new, strict=True))
        if abs(a - b) > 1e-12
    ]
    return "self-adaptation changed " + (", ".join(changed) or "nothing")


def cmd_demo(args) -> int:
    """The saddle weld with the torch22 bent torch: RMRC, TWA (eq 4.13), TWA self-adapted."""
    from ..adapt.self_adaptation import self_adapt
    from ..adapt.task import AdaptTask, subsample
    from ..errors import Interrupted
    from ..rundir import RunDir, held_signals
    from ..scenarios import get_scenario
    from ..twa.follow import follow_path

    sc = get_scenario("m710_saddle_weld_torch22")
    robot = sc.make_robot()
    full = sc.full_path()
    # the demo refreshes its own folder: only the files of its previous run are replaced
    with RunDir(args.out, force=True, command="demo") as run:
        say(
            f"twa-pin demo: {sc.robot}, saddle weld with the torch22 bent torch, {len(full)} "
            f"points, {full.duration:.0f} s"
        )
        results: dict = {}
        adapted = None
        try:
            results["rmrc"] = follow_path(robot, full, sc.q0, method="rmrc")
            results["twa"] = follow_path(robot, full, sc.q0, method="twa", w=sc.w, k=sc.k)
            # Algorithm 4.1 on every 5th point of the path, then the adapted weights on all of it
            adapted = self_adapt(
                AdaptTask(robot, subsample(sc.path, 5, sc.turns), sc.q0, sc.w, sc.k),
                progress=False,
            )
            if adapted.interrupted:  # it kept its best so far; the demo stops here
                raise Interrupted(Interrupted.last_signum)
            results["twa_adapted"] = follow_path(
                robot, full, sc.q0, method="twa", w=adapted.w, k=adapted.k
            )
        except KeyboardInterrupt:  # Ctrl-C / SIGTERM: keep the runs that finished
            if results:
                with held_signals():
                    _write(run, robot, results, adapted, sc)
            raise
        with held_signals():
            table, note = _write(run, robot, results, adapted, sc)
    say(table)
    say(note)
    say(f"wrote results, plots and the replay {run.out.resolve() / 'twa' / 'replay.html'}")
    return 0


def _write(run, robot, results: dict, adapted, sc) -> tuple[str, str]:
    """The demo's files for the runs in ``results`` into ``run``'s staging folder, swapped in;
    returns the side-by-side table and the line saying what the self-adaptation changed."""
    from ..files import atomic_write_text
    from ..twa.output import write_json

    rows = [(label, res.metrics()) for label, res in results.items()]
    table = demo_table(rows)
    for label, res in results.items():
        sub = run.path / label
        sub.mkdir(exist_ok=True)
        write_outputs(sub, robot, res, html=(label == "twa"))
    note = "self-adaptation: interrupted"
    if adapted is not None and "twa_adapted" in results:
        note = adapted_note(sc.w, sc.k, adapted.w, adapted.k, adapted.improved)
        write_json(
            run.path / "twa_adapted" / "weights.json",
            {
                "w": adapted.w.tolist(),
                "k": adapted.k.tolist(),
                "improved": adapted.improved,
                "search": adapted.message,
                "note": note,
            },
        )
    atomic_write_text(run.path / "summary.md", f"# twa-pin demo: {sc.name}\n\n{table}\n\n{note}\n")
    run.commit()
    return table, note
