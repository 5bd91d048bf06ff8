"""``twa-pin reproduce ch3|ch4|ch5|ch6|all [--out docs] [--timing]``: regenerate the
reproduction pages of the thesis's chapters (``docs/reproduce_ch*.md`` and their PNGs).

Chapters 3–4 are :mod:`twa_pin.reproduce`; chapters 5–6 are ``reproduce_ch5(out_dir)`` and
``reproduce_ch6(out_dir)`` of ``twa_pin.reproduce_ch56``, imported only when asked for (exit 2
with one line if that module is missing; ``all`` still writes the chapters that exist).
"""

from __future__ import annotations

import importlib
import sys
import time

CHAPTERS = ("ch3", "ch4", "ch5", "ch6")


def _chapter_function(chapter: str):
    if chapter in ("ch3", "ch4"):
        from . import reproduce

        return getattr(reproduce, f"reproduce_{chapter}")
    try:
        module = importlib.import_module("twa_pin.reproduce_ch56")
    except ModuleNotFoundError as exc:
        if exc.name != "twa_pin.reproduce_ch56":
            raise
        return None
    return getattr(module, f"reproduce_{chapter}", None)


def cmd_reproduce(args) -> int:
    chapters = CHAPTERS if args.chapter == "all" else (args.chapter,)
    funcs = {c: _chapter_function(c) for c in chapters}
    missing = [c for c, f in funcs.items() if f is None]
    for func in funcs.values():
        if func is None:
            continue
        start = time.perf_counter()
        path = func(args.out)
        print(f"wrote {path} ({time.perf_counter() - start:.0f} s)", flush=True)
    if args.timing and "ch3" in chapters:
        from .reproduce import table_3_4_timing

        r = table_3_4_timing()
        print(
            "Table 3.4 ratios augmented/TWA on this machine (vary by machine, not committed): "
            f"whole iteration {r['whole']:.1f} (thesis {r['thesis_whole']:.1f}), "
            f"line 9 {r['line9']:.1f} (thesis {r['thesis_line9']:.1f})"
        )
    if missing:
        print(
            f"twa-pin: error: {', '.join(missing)} not available "
            "(twa_pin.reproduce_ch56 is missing or lacks reproduce_ch5/reproduce_ch6)",
            file=sys.stderr,
        )
        return 2
    return 0


def register(subparsers) -> None:
    """Add the ``reproduce`` subcommand to the ``twa-pin`` parser."""
    p = subparsers.add_parser("reproduce", help="regenerate docs/reproduce_ch*.md and figures")
    p.add_argument("chapter", choices=(*CHAPTERS, "all"))
    p.add_argument("--out", default="docs", help="output folder [docs]")
    p.add_argument(
        "--timing", action="store_true", help="ch3: also measure and print Table 3.4's ratios"
    )
    p.set_defaults(func=cmd_reproduce)
