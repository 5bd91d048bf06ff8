"""``twa-pin reproduce ch3|ch4|ch5|ch6|initial|all [--out docs] [--timing]``: regenerate the
reproduction pages of the thesis's chapters (``docs/reproduce_ch*.md`` and their PNGs).

``calibrate`` is not a page of ``all``: it reruns the Test I calibration search of the M-710
saddle weld (:mod:`twa_pin.reproduce.calibrate`, a few minutes) and writes
``docs/reproduce_calibrate.md``; ``all`` regenerates the pages from the fit stored in
:data:`twa_pin.scenarios.SADDLE_FIT`. ``fit-ch3|fit-ch3m16|fit-ch5|fit-ch6`` rerun the fits of
what the thesis leaves unprinted for chapters 3, 5 and 6
(:mod:`twa_pin.reproduce.fit_ch3_5_6`) and print their result.

Chapters 3–4 are :mod:`twa_pin.reproduce.ch3_4`, chapters 5–6 :mod:`twa_pin.reproduce.ch5_6`,
each imported only when asked for.
"""

from __future__ import annotations

import time

#: Pages ``all`` regenerates, in order; ``initial`` is ``docs/initial_posture.md``.
CHAPTERS = ("ch3", "ch4", "ch5", "ch6", "initial")
#: Searches of :mod:`twa_pin.reproduce.fit_ch3_5_6` (print the fit; minutes; not in ``all``).
FITS = ("fit-ch3", "fit-ch3m16", "fit-ch5", "fit-ch6")


def _chapter_function(chapter: str):
    """The function that writes one chapter's page: ``reproduce_chN(out_dir) -> Path``."""
    if chapter == "calibrate":
        from ..reproduce.calibrate import reproduce_calibrate

        return reproduce_calibrate
    if chapter == "initial":
        from ..reproduce.initial_posture import write_initial_posture

        return write_initial_posture
    if chapter in ("ch3", "ch4"):
        from ..reproduce import ch3_4 as module
    else:
        from ..reproduce import ch5_6 as module
    return getattr(module, f"reproduce_{chapter}")


def cmd_reproduce(args) -> int:
    from .common import Phases, progress_bar

    phases = Phases(getattr(args, "verbose", False))

    if args.chapter in FITS:
        from ..reproduce.fit_ch3_5_6 import main as fit_main

        return fit_main([args.chapter.removeprefix("fit-")])
    chapters = CHAPTERS if args.chapter == "all" else (args.chapter,)
    bar = progress_bar(args, len(chapters), "twa-pin reproduce", unit="page")
    for chapter in chapters:
        bar.set_postfix_str(chapter)
        start, cpu = time.perf_counter(), time.process_time()
        fn = _chapter_function(chapter)
        with phases(f"page {chapter}"):
            if chapter in ("ch3", "ch4"):  # these report their steps: shown on the bar
                path = fn(
                    args.out, progress=lambda msg, c=chapter: bar.set_postfix_str(f"{c}: {msg}")
                )
            else:
                path = fn(args.out)
        bar.update()
        bar.clear()
        print(
            f"wrote {path} ({time.perf_counter() - start:.0f} s wall, "
            f"{time.process_time() - cpu:.0f} s CPU of this process for the page)",
            flush=True,
        )
    bar.close()
    phases.summary()
    if args.timing and "ch3" in chapters:
        from ..reproduce.ch3_4 import table_3_4_timing

        r = table_3_4_timing()
        print(
            "Table 3.4 ratios augmented/TWA on this machine (vary by machine, not committed): "
            f"whole iteration {r['whole']:.1f} (thesis {r['thesis_whole']:.1f}), "
            f"line 9 {r['line9']:.1f} (thesis {r['thesis_line9']:.1f})"
        )
    return 0


def register(subparsers) -> None:
    """Add the ``reproduce`` subcommand to the ``twa-pin`` parser."""
    p = subparsers.add_parser("reproduce", help="regenerate docs/reproduce_ch*.md and figures")
    p.add_argument(
        "chapter",
        choices=(*CHAPTERS, "all", "calibrate", *FITS),
        help="a page, all of them, calibrate (the Test I search) or a fit (neither part of all)",
    )
    p.add_argument("--out", default="docs", help="output folder [docs]")
    p.add_argument(
        "--timing", action="store_true", help="ch3: also measure and print Table 3.4's ratios"
    )
    from .common import add_progress_options

    add_progress_options(p)
    p.set_defaults(func=cmd_reproduce)
