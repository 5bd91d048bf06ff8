"""The public API (``twa_pin.<name>``): every name resolves lazily, importing the package or
running a light command loads no heavy package, and the examples in the docstrings of the
modules behind it run as doctests."""

from __future__ import annotations

import doctest
import importlib

import pytest

import twa_pin

MODULES = sorted({"twa_pin", *twa_pin._LAZY.values(), "twa_pin.model.frames"})


def test_every_public_name_resolves():
    for name in twa_pin.__all__:
        assert getattr(twa_pin, name) is not None, name
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        twa_pin.nope  # noqa: B018


def test_methods_follow_the_registry():
    from twa_pin.twa.solvers import method_names

    assert twa_pin.METHODS == method_names() == ("twa", "rmrc", "augmented", "householder", "gpm")


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples_run(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0, f"{name}: {result.failed} of {result.attempted} examples failed"


def test_the_public_api_carries_examples():
    attempted = sum(
        doctest.testmod(importlib.import_module(n), report=False).attempted for n in MODULES
    )
    assert attempted >= 12


HEAVY = ("matplotlib", "meshcat", "numba", "pandas", "dask")


@pytest.mark.parametrize("argv", [["--help"], ["robots"], ["solve", "--help"], ["map", "--help"]])
def test_light_commands_import_no_heavy_package(argv):
    """`twa-pin --help` and `twa-pin robots` load none of the heavy packages (a fresh
    interpreter, so nothing imported by other tests counts)."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from twa_pin.cli import main\n"
        "try:\n"
        f"    main({argv!r})\n"
        "except SystemExit:\n"
        "    pass\n"
        f"print('HEAVY:' + ','.join(m for m in {HEAVY!r} if m in sys.modules))\n"
    )
    out = (
        subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
        )
        .stdout.strip()
        .splitlines()
    )
    assert out[-1] == "HEAVY:", f"{argv} imported {out[-1]}"


def test_top_level_help_loads_neither_numpy_nor_pinocchio():
    """`twa-pin --help` builds the whole parser (every subcommand's options, `--method`'s and
    `--start`'s choices) without numpy or Pinocchio (issue 15: `--help` ≤ 1.5× the bare
    `import pinocchio, numpy`); `solve --help` lists the registered methods."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from twa_pin.cli import main\n"
        "try:\n"
        "    main(['--help'])\n"
        "except SystemExit:\n"
        "    pass\n"
        "print('LOADED:' + ','.join(m for m in ('numpy', 'pinocchio') if m in sys.modules))\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert run.stdout.strip().splitlines()[-1] == "LOADED:"
    helped = subprocess.run(
        [sys.executable, "-m", "twa_pin.cli", "solve", "--help"],
        capture_output=True,
        text=True,
        timeout=120,
    ).stdout
    assert "twa, rmrc, augmented" in helped and "global" in helped


def test_importing_twa_pin_costs_its_errors_only():
    """Only the errors and the pure-Python display helpers (no numpy, no Pinocchio)."""
    import subprocess
    import sys

    code = "import sys, twa_pin; print(sorted(m for m in sys.modules if m.startswith('twa_pin')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "['twa_pin', 'twa_pin.display', 'twa_pin.errors']"
    assert "numpy" not in subprocess.run(
        [sys.executable, "-c", "import sys, twa_pin; print(list(sys.modules))"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split("'")
