"""``twa-pin adapt``: weight adaptation of chapter 5 (``--mode self``) or 6 (``--mode dynamic``).

Takes the ``solve`` options (robot, tool, path or scenario, weights as the initial ones, …)
and writes into ``--out``:

* ``--mode self``: ``weights.json`` (adapted ``w``, ``k``, initial ones, IWS report, JTPEA
  scores), ``trials.csv`` (every TWA run of the search), ``joints.csv``, ``metrics.json`` and
  the standard plots of the adapted run;
* ``--mode dynamic``: ``weights_profile.csv`` (``t, w1..wn, k1..kn, c_joint, c_sing`` along
  the path), ``rounds.json`` (Algorithm 6.1's runs), ``joints.csv``, ``metrics.json``, plots.

Exit status 0 when the adaptation succeeded; **5** (``EXIT_NOT_ADAPTED``) when ``--mode self``
found no weights better than the initial ones or ``--mode dynamic`` ended without meeting the
requirements — the first line of the output says which, and the files are written either way.
Ctrl-C during the search writes the best found so far and exits 130 with one line.
"""

from __future__ import annotations

import math
import sys

from ..errors import InputError, Interrupted


def register(subparsers) -> None:
    """Add the ``adapt`` subcommand (picked up by :func:`twa_pin.cli.build_parser`)."""
    from .common import add_progress_options, add_solve_options

    p = subparsers.add_parser("adapt", help="adapt the TWA weights (thesis chapters 5-6)")
    add_solve_options(p)
    p.add_argument("--mode", choices=("self", "dynamic"), default="self",
                   help="self: Algorithm 4.1 (ch. 5); dynamic: Algorithm 6.1 (ch. 6)")  # fmt: skip
    p.add_argument("--stride", type=int, default=1, help="use every N-th path point [1]")
    p.add_argument("--turns", type=int, help="turns of the path [the scenario's, else 1]")
    p.add_argument("--joints", help="self: joints to tune, 1-based [IWS's two]")
    p.add_argument("--rounds", type=int, default=1, help="self: tuning rounds [1]")
    p.add_argument("--max-evals", type=int, default=60, help="self: TWA runs per joint [60]")
    p.add_argument("--beta-th", type=float, default=75.0, help="dynamic: beta_th [deg] [75]")
    p.add_argument("--max-rounds", type=int, default=6, help="dynamic: TWA runs [6]")
    p.add_argument("--window", type=float, default=0.2,
                   help="dynamic: adaptation window, share of the path [0.2]")  # fmt: skip
    p.add_argument("--max-speed", type=float, default=45.0,
                   help="dynamic: joint speed requirement [deg/s] [45]")  # fmt: skip
    p.add_argument("--max-ps", type=float, default=20.0,
                   help="dynamic: omega_ps requirement [20]")  # fmt: skip
    add_progress_options(p, no_progress_alias=True)
    p.set_defaults(func=cmd_adapt)


def _task(args):
    """The :class:`~twa_pin.adapt.task.AdaptTask` of the command line."""
    from ..adapt.task import AdaptTask, subsample
    from .common import say_read_summary, solve_inputs

    robot, path, q0, overrides = solve_inputs(args)
    say_read_summary(path)
    turns = args.turns
    if args.scenario:
        from ..scenarios import get_scenario

        sc = get_scenario(args.scenario)  # its joint limits are applied by _solve_inputs
        turns = sc.turns if turns is None else turns
        # subsample ONE turn, then repeat it: solve_inputs's path already holds sc.turns
        # turns, and repeating that again ran 4 turns (the critical instants of rounds.json
        # fell in turns 3-4, e.g. 382.57 s, where docs/reproduce_ch6.md says 116.6 s)
        path = sc.path
    if args.stride < 1 or (turns is not None and turns < 1):
        raise InputError("--stride and --turns must be >= 1")
    path = subsample(path, args.stride, turns or 1)
    w0 = overrides.pop("w", 0.01)
    k0 = overrides.pop("k", 0.01)
    overrides.pop("method", None)
    if args.method != "twa":
        raise InputError("adapt tunes TWA's weights: --method must be twa")
    return AdaptTask(robot, path, q0, w0, k0, overrides), robot


def _joints(text: str | None, n: int):
    if text is None:
        return None
    try:
        joints = [int(x) for x in text.replace(",", " ").split()]
    except ValueError:
        raise InputError(f"--joints: {text!r} is not a list of joint numbers") from None
    if not joints or any(not 1 <= j <= n for j in joints):
        raise InputError(f"--joints: joints are numbered 1..{n}, got {text!r}")
    return joints


def cmd_adapt(args) -> int:
    """Run the adaptation and write its files; returns the exit status."""
    from ..files import atomic_write_text
    from ..rundir import RunDir, held_signals
    from ..twa.output import write_json
    from .common import EXIT_NOT_ADAPTED, Phases, limit_warning, say, write_outputs

    phases = Phases(getattr(args, "verbose", False))
    with phases("inputs (scenario/path, robot)"):
        task, robot = _task(args)
    with RunDir(args.out, args.force, "adapt") as run:
        out = run.path
        files = []
        if args.mode == "self":
            from ..adapt.lsm import LSMSettings
            from ..adapt.self_adaptation import self_adapt

            joints = _joints(args.joints, robot.n)
            with phases("self-adaptation (every TWA trial)"):
                sa = self_adapt(
                    task,
                    joints=joints,
                    rounds=args.rounds,
                    lsm=LSMSettings(max_evals=args.max_evals),
                    progress=not args.quiet,
                )
            result, interrupted, message = sa.result, sa.interrupted, sa.message
            extra = {"adaptation": sa.as_dict()}
            success = sa.improved
            summary = (
                f"self-adaptation of joints {list(sa.joints)}: JTPEA {sa.score0.key:.4g} -> "
                f"{sa.score.key:.4g}, {len(sa.trials)} trials"
            )
            verdict = (
                "better weights found" if success else "no better weights found (initial ones kept)"
            )
            with held_signals():
                files.append(write_json(out / "weights.json", sa.as_dict()))
                files.append(atomic_write_text(out / "trials.csv", sa.trials_csv()))
        else:
            from ..adapt.dynamic import DynamicParams, Requirements, dynamic_adapt

            with phases("dynamic adaptation (every TWA run)"):
                da = dynamic_adapt(
                    task,
                    params=DynamicParams(beta_th=math.radians(args.beta_th)),
                    requirements=Requirements(
                        max_ps=args.max_ps, max_speed=math.radians(args.max_speed)
                    ),
                    window=args.window,
                    max_rounds=args.max_rounds,
                    progress=not args.quiet,
                )
            result, interrupted, message = da.result, da.interrupted, da.message
            extra = {"adaptation": da.as_dict()}
            success = da.met
            summary = f"dynamic adaptation: {message}; chosen run {da.chosen}"
            verdict = "requirements met" if success else "requirements not met (best run written)"
            with held_signals():
                if da.result is not None:
                    files.append(atomic_write_text(out / "weights_profile.csv", da.profile_csv()))
                files.append(write_json(out / "rounds.json", da.as_dict()))
        with phases("outputs (CSV, JSON, plots)"), held_signals():
            if result is not None:
                if interrupted:
                    extra["interrupted"] = True
                files += write_outputs(out, robot, result, False, extra)
            # an interrupt before the first trial finished leaves the folder as it was
            final = run.commit() if result is not None or not interrupted else []
    if interrupted:
        print(
            f"twa-pin: interrupted; best so far written to {run.out} ({message})", file=sys.stderr
        )
        return 128 + Interrupted.last_signum  # 130 for Ctrl-C, 143 for SIGTERM
    # the first line says whether the adaptation succeeded (exit 5 when not)
    say(f"adapt: {verdict}")
    say(summary)
    for f in final:
        say(f"wrote {f}")
    if result is not None:
        warning = limit_warning(result)
        if warning:
            say(f"warning: {warning}")
    phases.summary()
    return 0 if success else EXIT_NOT_ADAPTED
