"""Settings of Algorithm 3.1 (:class:`Settings`) and the kernel choice.

One dataclass for every run of :func:`twa_pin.twa.follow.follow_path`; copies are made with
:meth:`Settings.with_overrides` (:func:`dataclasses.replace`), never through ``__dict__``.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field, fields, replace

from numpy.typing import ArrayLike

from ..errors import InputError
from .projectors import get_task
from .secondary import DEFAULT_OMEGA_O, SINGULARITY_TASKS
from .solvers import Damping, check_method

__all__ = [
    "KERNELS",
    "REDUNDANT_STEPS",
    "Settings",
    "check_kernel",
    "literal_line_9",
    "redundant_step_default",
]

#: ``auto``: the fused kernel of :mod:`twa_pin.twa.fast` where it applies, else the reference
#: loop; ``fast``: the fused kernel or an :class:`InputError`; ``reference``: always the loop.
KERNELS = ("auto", "fast", "reference")
#: The iterations of a path point that carry the secondary term (:attr:`Settings.redundant_step`).
REDUNDANT_STEPS = ("first", "every")
#: The rule a new :class:`Settings` gets when none is given (:func:`redundant_step_default`).
_REDUNDANT_DEFAULT = ["first"]


@contextmanager
def redundant_step_default(rule: str) -> Iterator[None]:
    """Within the block, a :class:`Settings` made without ``redundant_step`` gets ``rule``
    (``"first"`` or ``"every"``); the previous default is restored on exit."""
    if rule not in REDUNDANT_STEPS:
        raise InputError(f"unknown redundant_step {rule!r}; known: {', '.join(REDUNDANT_STEPS)}")
    before = _REDUNDANT_DEFAULT[0]
    _REDUNDANT_DEFAULT[0] = rule
    try:
        yield
    finally:
        _REDUNDANT_DEFAULT[0] = before


#: Decorator (and context manager): run with ``redundant_step="every"`` as the default. The
#: thesis's reproduction pages run Algorithm 3.1's line 9 literally (h at every iteration), the
#: rule under which the saddle weld was calibrated (docs/conventions.md). A
#: :func:`contextlib.contextmanager` object is a ``ContextDecorator``: each call enters anew.
literal_line_9 = redundant_step_default("every")


def check_kernel(kernel: str) -> str:
    """``kernel`` if known; :class:`InputError` listing the kernels otherwise."""
    if kernel not in KERNELS:
        raise InputError(f"unknown kernel {kernel!r}; known: {', '.join(KERNELS)}")
    return kernel


@dataclass
class Settings:
    """Settings of Algorithm 3.1 (defaults in brackets are the thesis's where it gives one).

    Attributes:
        method: line-9 method, a name of the registry (:data:`twa_pin.twa.solvers.REGISTRY`).
        task: Table 3.6 case for ``twa`` (``spin_free`` = 3-D position + 2-D orientation).
        w: joint-limit weights, scalar or ``(n,)`` [0.01, eq. 3.32].
        q_ref: reference posture θ̄ of the joint-limit term ``(n,)`` [mid-range, eq. 3.10];
            the PUMA example uses θ₀ of eq. 3.18 (eq. 3.17).
        k: singularity weights, scalar or ``(n,)``; 0 disables the term [0].
        omega_o: ω_ps threshold of the singularity term [5, §4.3.1].
        singularity_task: ``thesis`` (eq. 4.9: pull toward θ_Ts while ω_ps ≥ ω_o) or a
            self-motion gradient (beyond the thesis, see
            :func:`twa_pin.twa.secondary.self_motion_gradient`):
            ``grad_log_mom``, ``grad_log_cond``, ``grad_log_ps``, applied at every iteration
            with gain ``k``.
        tol_pos: position tolerance [m].
        tol_tilt: tool-axis tilt tolerance (full orientation for full-pose methods) [rad].
        max_iter: iteration cap per point.
        fixed_iterations: if set, exactly this many iterations per point (Table 3.2 mode).
        max_step: largest joint displacement of one iteration [rad]; bigger steps are scaled.
        redundant_step: the iterations of a point that carry the secondary term ``h`` (h_J,
            eq 4.9's h_S and the clearance term; eqs 3.8, 4.10, 2.25): ``"first"`` — the first
            iteration only, the others are task-only corrections to the tolerance, so the
            self-motion of a point is one rate step whatever the number of corrections [the
            default; docs/conventions.md]; ``"every"`` — every iteration, line 9 of Algorithm
            3.1 read literally (Table 3.2's fixed-count mode uses it). The θ_Ts latch is
            updated where h_S is computed, so with ``"first"`` once per path point.
        fail_pos: residual position error that makes a point unreachable [m].
        fail_tilt: residual tilt that makes a point unreachable [rad].
        damping: damped pseudo-inverse settings near singularities.
        kernel: ``"auto"`` (the fused kernel of :mod:`twa_pin.twa.fast` where it applies, else the
            reference loop), ``"fast"`` (the fused kernel, :class:`InputError` where it does
            not apply) or ``"reference"`` (this module's loop, always).
    """

    method: str = "twa"
    task: str = "spin_free"
    w: ArrayLike | float | None = 0.01
    q_ref: ArrayLike | None = None
    k: ArrayLike | float | None = 0.0
    omega_o: float = DEFAULT_OMEGA_O
    singularity_task: str = "thesis"
    tol_pos: float = 1e-7
    tol_tilt: float = 1e-7
    max_iter: int = 50
    fixed_iterations: int | None = None
    max_step: float = 0.5
    redundant_step: str = field(default_factory=lambda: _REDUNDANT_DEFAULT[0])
    fail_pos: float = 1e-3
    fail_tilt: float = 1e-2
    damping: Damping = field(default_factory=Damping)
    kernel: str = "auto"

    def check(self) -> Settings:
        """Validate; raises :class:`InputError` naming the bad setting."""
        check_method(self.method)
        get_task(self.task)
        check_kernel(self.kernel)
        if self.singularity_task not in SINGULARITY_TASKS:
            raise InputError(
                f"unknown singularity_task {self.singularity_task!r}; "
                f"known: {', '.join(SINGULARITY_TASKS)}"
            )
        for name in ("omega_o", "tol_pos", "tol_tilt", "max_step", "fail_pos", "fail_tilt"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise InputError(f"setting {name} must be a positive number, got {v!r}")
        if not (isinstance(self.max_iter, int) and self.max_iter >= 1):
            raise InputError(f"setting max_iter must be an integer >= 1, got {self.max_iter!r}")
        if self.redundant_step not in REDUNDANT_STEPS:
            raise InputError(
                f"unknown redundant_step {self.redundant_step!r}; "
                f"known: {', '.join(REDUNDANT_STEPS)}"
            )
        if self.fixed_iterations is not None and not (
            isinstance(self.fixed_iterations, int) and self.fixed_iterations >= 1
        ):
            raise InputError(f"fixed_iterations must be >= 1, got {self.fixed_iterations!r}")
        if isinstance(self.damping, tuple) and not isinstance(self.damping, Damping):
            self.damping = Damping(*self.damping)
        return self

    def with_overrides(self, **overrides) -> Settings:
        """A checked copy with ``overrides`` replacing fields (:func:`dataclasses.replace`).

        Raises:
            InputError: an unknown field name, or a bad value (:meth:`check`).
        """
        unknown = sorted(set(overrides) - {f.name for f in fields(self)})
        if unknown:
            raise InputError(f"unknown setting(s) {', '.join(unknown)}")
        return replace(self, **overrides).check()
