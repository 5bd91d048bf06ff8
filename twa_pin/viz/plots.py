"""Plots of solved trajectories: joints, joint rates, singularity indices, sub-displacements.

Every function takes one :class:`~twa_pin.twa.result.Result` or a sequence of them (drawn on the
same axes, one line per result, labelled by ``Result.method`` unless ``labels`` is given),
returns a :class:`matplotlib.figure.Figure` (shown inline when it is a notebook cell's value)
and, when ``path`` is given, also saves it.

A figure explains itself: its title names the robot, the path and the method(s)
(:func:`context_line`; a ``title`` given goes on the line above), several results get one
legend under all panels, the panels share the time axis, and the y range holds every value
drawn — a trajectory that leaves its joint limits shows by how much instead of being cut.

The figures are built on :class:`matplotlib.figure.Figure` directly, never through
``pyplot``'s global state, so they work headless (``Agg``) and in threads. Saved files are
byte-stable: fixed DPI and no time stamp or software version in the metadata, so documents
regenerated from the same results do not change.

Units: time [s]; revolute joints in [deg] (``degrees=True``, the default) or [rad];
prismatic joints in [m]; sub-displacement norms in [rad] (SPEC §2).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from ..errors import InputError
from ..files import atomic_path
from ..planning.redundancy_map import trajectory_psi
from ..twa.result import SUB_DISPLACEMENTS, Result

__all__ = [
    "DEFAULT_OMEGA_O",
    "DPI",
    "context_line",
    "plot_clearance",
    "plot_indices",
    "plot_joint_velocities",
    "plot_joints",
    "plot_sub_displacements",
    "save_figure",
    "save_standard_plots",
]

#: Resolution of saved raster figures [dots per inch].
DPI = 100
#: Default threshold ω_o of the singularity parameter ω_ps (SPEC §2, eq. 4.9).
DEFAULT_OMEGA_O = 5.0
#: Share of each joint's range drawn as a warning band inside its limits.
DEFAULT_MARGIN = 0.05

_SUB_TITLES = {
    "task": "task  ‖J⁺Tt‖",
    "joint_limits": "joint limits  ‖J⁺(1−T)J h_w‖",
    "singularity": "singularity  ‖J⁺(1−T)J h_k‖",
}

#: Metadata keys that matplotlib would otherwise fill with a version or a date, per format.
_STABLE_METADATA = {
    "png": {"Software": None},
    "pdf": {"Creator": None, "Producer": None, "CreationDate": None},
    "svg": {"Creator": None, "Date": None},
}


# --------------------------------------------------------------------------- helpers


def _as_results(results: Result | Sequence[Result]) -> list[Result]:
    """One result or several as a non-empty list with matching joint counts."""
    items = [results] if isinstance(results, Result) else list(results)
    if not items:
        raise InputError("no result to plot")
    for i, r in enumerate(items):
        if not isinstance(r, Result):
            raise InputError(f"item {i} is a {type(r).__name__}, not a Result")
    n = {r.q.shape[1] for r in items}
    if len(n) > 1:
        raise InputError(f"results have different joint counts {sorted(n)}: cannot overlay")
    return items


def _labels(items: list[Result], labels: Sequence[str] | None) -> list[str]:
    """Legend labels: given ones, else the method names (made unique with the robot/index)."""
    if labels is not None:
        labels = [str(s) for s in labels]
        if len(labels) != len(items):
            raise InputError(f"{len(labels)} labels for {len(items)} results")
        return labels
    out = [r.method for r in items]
    if len(set(out)) < len(out):
        out = [f"{r.method} ({r.robot})" for r in items]
    if len(set(out)) < len(out):
        out = [f"{r.method} #{i + 1}" for i, r in enumerate(items)]
    return out


def _revolute_mask(n: int, revolute: ArrayLike | None) -> np.ndarray:
    if revolute is None:
        return np.ones(n, dtype=bool)
    mask = np.asarray(revolute, dtype=bool).reshape(-1)
    if mask.shape != (n,):
        raise InputError(f"revolute mask has {mask.size} entries for {n} joints")
    return mask


def _joint_names(n: int, joint_names: Sequence[str] | None) -> list[str]:
    if joint_names is None:
        return [f"θ{i + 1}" for i in range(n)]
    names = [str(s) for s in joint_names]
    if len(names) != n:
        raise InputError(f"{len(names)} joint names for {n} joints")
    return names


def _grid(fig: Figure, count: int, ncols: int) -> list[Axes]:
    """``count`` axes on a grid sharing the time axis; unused cells are removed. The grid is
    placed by :func:`_fixed_layout` (room for a figure title is kept)."""
    ncols = max(1, min(ncols, count))
    nrows = -(-count // ncols)
    axes = fig.subplots(nrows, ncols, sharex=True, squeeze=False).reshape(-1)
    _fixed_layout(fig, nrows, ncols, title=True)
    for ax in axes[count:]:
        fig.delaxes(ax)
    return list(axes[:count])


def _finite(a: np.ndarray) -> np.ndarray:
    """``a`` as floats with ``inf`` replaced by ``nan`` (matplotlib leaves a gap there)."""
    a = np.array(a, dtype=float)
    a[~np.isfinite(a)] = np.nan
    return a


def _new_figure(nrows: int, height_per_row: float = 1.9, width: float = 10.0) -> Figure:
    """A figure for ``nrows`` rows of axes. Its layout is fixed in inches
    (:func:`_fixed_layout`), not solved by matplotlib's constrained layout, whose cost grows
    with every tick label it measures (half the time of ``twa-pin solve`` before)."""
    return Figure(figsize=(width, max(2.5, height_per_row * nrows + 0.8)))


#: Fixed margins [inch]: left (tick labels + y label), right, bottom (x label), top (axes
#: title), top with a figure title; gaps between rows (title + tick labels) and columns.
_MARGINS = {"left": 0.8, "right": 0.15, "bottom": 0.5, "top": 0.35, "suptitle": 0.65}
_GAPS = {"row": 0.55, "col": 0.9}


def _fixed_layout(fig: Figure, nrows: int, ncols: int, title: bool) -> None:
    """Place the axes grid with fixed margins (:data:`_MARGINS`, :data:`_GAPS`) [inch]."""
    width, height = fig.get_size_inches()
    top = _MARGINS["suptitle" if title else "top"]
    left, right, bottom = _MARGINS["left"], _MARGINS["right"], _MARGINS["bottom"]
    ax_h = max(0.3, (height - top - bottom - (nrows - 1) * _GAPS["row"]) / nrows)
    ax_w = max(0.3, (width - left - right - (ncols - 1) * _GAPS["col"]) / ncols)
    fig.subplots_adjust(
        left=left / width,
        right=1.0 - right / width,
        bottom=bottom / height,
        top=1.0 - top / height,
        hspace=_GAPS["row"] / ax_h,
        wspace=_GAPS["col"] / ax_w,
    )


def decimate_minmax(x: ArrayLike, y: ArrayLike, columns: int) -> tuple[np.ndarray, np.ndarray]:
    """The points of the line ``(x, y)`` a raster of ``columns`` pixel columns can show.

    The samples are split into ``columns`` consecutive bins of equal count; each bin keeps its
    minimum and its maximum (in their order along the line), so every peak and every trough
    of the full line is drawn — striding would drop them. NaN samples are ignored within a
    bin; an all-NaN bin keeps a NaN (a gap). Lines of at most ``2 columns`` points are
    returned unchanged. The first and last samples are always kept.

    Args:
        x: ``(N,)`` abscissae in increasing order (time [s] or index).
        y: ``(N,)`` ordinates.
        columns: pixel columns of the axes, ``>= 1``.

    Returns:
        ``(x, y)`` of at most ``2 columns + 2`` points.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    n, columns = len(y), max(1, int(columns))
    if n <= 2 * columns:
        return x, y
    per = -(-n // columns)
    rows = -(-n // per)
    pad = np.full(rows * per, np.nan)
    pad[:n] = y
    grid = pad.reshape(rows, per)
    nan = np.isnan(grid)
    lo = np.where(nan, np.inf, grid).argmin(axis=1)
    hi = np.where(nan, -np.inf, grid).argmax(axis=1)
    first, second = np.minimum(lo, hi), np.maximum(lo, hi)
    base = np.arange(rows) * per
    idx = np.column_stack([base + first, base + second]).reshape(-1)
    idx = np.minimum(idx, n - 1)
    idx = np.concatenate([[0], idx, [n - 1]])
    keep = np.concatenate([[True], np.diff(idx) != 0])
    idx = idx[keep]
    return x[idx], y[idx]


def _line(ax: Axes, x, y, **kwargs) -> None:
    """``ax.plot`` of ``(x, y)`` decimated to the axes' pixel columns (:func:`decimate_minmax`)."""
    fig = ax.get_figure()
    columns = int(np.ceil(ax.get_position().width * fig.get_figwidth() * DPI))
    ax.plot(*decimate_minmax(x, y, columns), **kwargs)


def _unique(values) -> list[str]:
    out: list[str] = []
    for v in values:
        if str(v) not in out:
            out.append(str(v))
    return out


def context_line(items: Sequence[Result]) -> str:
    """``robot · path · method`` of the results drawn (several joined: ``rmrc vs twa``)."""
    return " · ".join(
        (
            ", ".join(_unique(r.robot for r in items)),
            ", ".join(_unique(r.path.name for r in items)),
            " vs ".join(_unique(r.method for r in items)),
        )
    )


def _finish(
    fig: Figure,
    axes: list[Axes],
    what: str,
    items: list[Result],
    title: str | None,
    path,
    legend: bool,
) -> Figure:
    """Common ending: x label on the bottom row, the legend, the title, optional save.

    The title always names the robot, the path and the method(s) (:func:`context_line`):
    ``what — context`` by default, ``title`` then the context on a second line when given.
    The legend of the results is one figure legend under the panels (so it is read with
    every panel, not only the first); a legend an axes already has (a threshold) stays.
    """
    for ax in axes:
        if ax.get_subplotspec().is_last_row() or ax is axes[-1]:
            ax.set_xlabel("t [s]")
        ax.grid(True, alpha=0.3)
    if legend and len(items) > 1:
        handles, names = [], []
        for handle, name in zip(*axes[0].get_legend_handles_labels(), strict=True):
            if not name.startswith("_") and name not in names:
                handles.append(handle)
                names.append(name)
        if handles:
            fig.legend(
                handles,
                names,
                loc="outside lower center",
                ncols=min(len(handles), 5),
                fontsize="small",
                frameon=False,
            )
    context = context_line(items) if items else ""
    if title:
        fig.suptitle(f"{title}\n{context}" if context else title)
    else:
        fig.suptitle(f"{what} — {context}" if context else what)
    if path is not None:
        save_figure(fig, path)
    return fig


def _fit_ylim(ax: Axes, values: Sequence[np.ndarray], lo: float, hi: float) -> None:
    """y-limits holding ``[lo, hi]`` and every finite value drawn, with a 4 % margin.

    Nothing plotted is ever clipped (a trajectory that leaves its limits shows how far).
    """
    finite = [v[np.isfinite(v)] for v in values]
    finite = [v for v in finite if v.size]
    top = max([hi, *(float(v.max()) for v in finite)])
    bottom = min([lo, *(float(v.min()) for v in finite)])
    pad = 0.04 * (top - bottom) if top > bottom else 1.0
    ax.set_ylim(bottom - pad, top + pad)


def save_figure(fig: Figure, path: str | Path, dpi: int = DPI) -> Path:
    """Save ``fig`` byte-stably (fixed DPI, no date or software in the metadata).

    The format follows the suffix (``.png``, ``.pdf``, ``.svg``); parent folders are
    created. The file is written to a temporary name and renamed, so a reader never sees
    half a figure.

    Returns:
        The path written.
    """
    path = Path(path)
    fmt = path.suffix.lower().lstrip(".") or "png"
    if fmt not in _STABLE_METADATA:
        raise InputError(f"{path}: unsupported figure format {fmt!r} (png, pdf, svg)")
    with atomic_path(path) as tmp:
        if fmt == "svg":
            import matplotlib

            with matplotlib.rc_context({"svg.hashsalt": "twa_pin"}):
                fig.savefig(tmp, format=fmt, dpi=dpi, metadata=_STABLE_METADATA[fmt])
        else:
            fig.savefig(tmp, format=fmt, dpi=dpi, metadata=_STABLE_METADATA[fmt])
    return path


# --------------------------------------------------------------------------- joints


def _limit_bands(ax: Axes, lo: float, hi: float, margin: float, values: Sequence[np.ndarray]):
    """Shade beyond the limits (red) and the warning margin inside them (orange).

    The y range holds the limits with 12 % of the range beyond each and every value of
    ``values`` (the lines drawn): nothing is clipped.
    """
    span = hi - lo
    pad = 0.12 * span if span > 0 else 1.0
    _fit_ylim(ax, values, lo - pad, hi + pad)
    bottom, top = ax.get_ylim()
    ax.axhspan(hi, top, color="tab:red", alpha=0.18, lw=0)
    ax.axhspan(bottom, lo, color="tab:red", alpha=0.18, lw=0)
    if margin > 0 and span > 0:
        ax.axhspan(hi - margin * span, hi, color="tab:orange", alpha=0.12, lw=0)
        ax.axhspan(lo, lo + margin * span, color="tab:orange", alpha=0.12, lw=0)
    ax.axhline(hi, color="tab:red", lw=0.8)
    ax.axhline(lo, color="tab:red", lw=0.8)
    ax.set_ylim(bottom, top)


def plot_joints(
    results: Result | Sequence[Result],
    path: str | Path | None = None,
    *,
    labels: Sequence[str] | None = None,
    joint_names: Sequence[str] | None = None,
    revolute: ArrayLike | None = None,
    degrees: bool = True,
    margin: float = DEFAULT_MARGIN,
    ncols: int = 2,
    title: str | None = None,
) -> Figure:
    """Joint positions over time, one subplot per joint, with the joint-limit bands.

    Beyond each limit is shaded red; the ``margin`` share of the range inside each limit is
    shaded orange (the zone the replay marks, :func:`twa_pin.viz.meshcat.marker_indices`). The
    limits drawn are those of the first result.

    Args:
        results: one result or several to overlay (same joint count).
        path: where to save the figure (see :func:`save_figure`); ``None``: do not save.
        labels: legend labels, one per result; default ``Result.method``.
        joint_names: subplot titles, default ``θ1 … θn``.
        revolute: boolean mask ``(n,)`` of revolute joints; default all revolute.
        degrees: revolute joints in [deg] (else [rad]); prismatic joints are always [m].
        margin: share of each joint range shaded as the warning band, in ``[0, 0.5)``.
        ncols: subplot columns.
        title: figure title.

    Returns:
        The figure: ``n`` axes, each with one line per result.
    """
    items = _as_results(results)
    if not 0.0 <= margin < 0.5:
        raise InputError(f"margin {margin}: expected a share of the joint range in [0, 0.5)")
    names = _labels(items, labels)
    n = items[0].q.shape[1]
    rev = _revolute_mask(n, revolute)
    jnames = _joint_names(n, joint_names)
    fig = _new_figure(-(-n // max(1, ncols)))
    axes = _grid(fig, n, ncols)
    for j, ax in enumerate(axes):
        scale = np.degrees(1.0) if (rev[j] and degrees) else 1.0
        unit = ("deg" if degrees else "rad") if rev[j] else "m"
        values = [r.q[:, j] * scale for r in items]
        _limit_bands(ax, items[0].lower[j] * scale, items[0].upper[j] * scale, margin, values)
        for r, y, label in zip(items, values, names, strict=True):
            _line(ax, r.t, y, lw=1.2, label=label)
        ax.set_title(jnames[j], fontsize="medium", y=1.0)  # fixed: no title search
        ax.set_ylabel(f"[{unit}]")
    return _finish(fig, axes, "Joint positions", items, title, path, legend=True)


def _joint_speed(result: Result, j: int) -> np.ndarray:
    """Column ``j`` of :attr:`Result.qd` ``(N,)`` [rad/s] or [m/s] — the same
    ``np.gradient`` on the one joint, so a long run never holds the ``(N, n)`` speeds."""
    if len(result) < 2:
        return np.zeros(len(result))
    return np.gradient(result.q[:, j], result.t)


def plot_joint_velocities(
    results: Result | Sequence[Result],
    path: str | Path | None = None,
    *,
    labels: Sequence[str] | None = None,
    joint_names: Sequence[str] | None = None,
    revolute: ArrayLike | None = None,
    degrees: bool = True,
    speed_limit: ArrayLike | None = None,
    ncols: int = 2,
    title: str | None = None,
) -> Figure:
    """Joint velocities ``Result.qd`` over time, one subplot per joint.

    Args:
        results: one result or several to overlay.
        path: where to save the figure; ``None``: do not save.
        labels: legend labels, one per result; default ``Result.method``.
        joint_names: subplot titles, default ``θ̇1 … θ̇n``.
        revolute: boolean mask ``(n,)`` of revolute joints; default all revolute.
        degrees: revolute rates in [deg/s] (else [rad/s]); prismatic ones in [m/s].
        speed_limit: joint-speed bound(s) [rad/s] or [m/s], scalar or ``(n,)``; drawn as
            dashed lines at ``±bound``.
        ncols: subplot columns.
        title: figure title.

    Returns:
        The figure: ``n`` axes, each with one line per result.
    """
    items = _as_results(results)
    names = _labels(items, labels)
    n = items[0].q.shape[1]
    rev = _revolute_mask(n, revolute)
    jnames = (
        [f"θ̇{i + 1}" for i in range(n)] if joint_names is None else _joint_names(n, joint_names)
    )
    bound = None
    if speed_limit is not None:
        try:
            bound = np.broadcast_to(np.asarray(speed_limit, dtype=float), (n,))
        except ValueError:
            raise InputError(f"speed_limit: expected a scalar or {n} values") from None
    fig = _new_figure(-(-n // max(1, ncols)))
    axes = _grid(fig, n, ncols)
    for j, ax in enumerate(axes):
        scale = np.degrees(1.0) if (rev[j] and degrees) else 1.0
        unit = ("deg/s" if degrees else "rad/s") if rev[j] else "m/s"
        for r, label in zip(items, names, strict=True):
            _line(ax, r.t, _joint_speed(r, j) * scale, lw=1.2, label=label)
        if bound is not None:
            for sign in (1.0, -1.0):
                ax.axhline(sign * bound[j] * scale, color="tab:red", ls="--", lw=0.8)
        ax.set_title(jnames[j], fontsize="medium", y=1.0)  # fixed: no title search
        ax.set_ylabel(f"[{unit}]")
    return _finish(fig, axes, "Joint velocities", items, title, path, legend=True)


# --------------------------------------------------------------------------- indices


def plot_indices(
    results: Result | Sequence[Result],
    path: str | Path | None = None,
    *,
    labels: Sequence[str] | None = None,
    omega_o: float | None = DEFAULT_OMEGA_O,
    log: bool = False,
    title: str | None = None,
) -> Figure:
    """The kinetostatic indices ω_mom, ω_cond and ω_ps over time (eqs 4.4–4.6).

    Three stacked subplots; the ω_ps one carries the threshold ω_o above which the
    singularity term of eq. (4.9) is active. Infinite values (exact singularities) leave a
    gap in the line.

    Args:
        results: one result or several to overlay.
        path: where to save the figure; ``None``: do not save.
        labels: legend labels, one per result; default ``Result.method``.
        omega_o: threshold ω_o drawn on the ω_ps subplot; ``None``: no line.
        log: logarithmic y axes for ω_cond and ω_ps.
        title: figure title.

    Returns:
        The figure: three axes (ω_mom, ω_cond, ω_ps), one line per result each.
    """
    items = _as_results(results)
    names = _labels(items, labels)
    fig = _new_figure(3, height_per_row=2.2)
    axes = _grid(fig, 3, 1)
    series = (
        ("mom", "ω_mom  (manipulability, eq. 4.4)"),
        ("cond", "ω_cond  (condition number, eq. 4.5)"),
        ("ps", "ω_ps  (parameter of singularity, eq. 4.6)"),
    )
    for ax, (attr, name) in zip(axes, series, strict=True):
        for r, label in zip(items, names, strict=True):
            _line(ax, r.t, _finite(getattr(r, attr)), lw=1.2, label=label)
        ax.set_title(name, fontsize="medium", y=1.0)  # fixed: no title search
        if log and attr != "mom":
            ax.set_yscale("log")
    if omega_o is not None:
        axes[2].axhline(
            float(omega_o), color="tab:red", ls="--", lw=1.0, label=f"ω_o = {omega_o:g}"
        )
        line = axes[2].get_lines()[-1]
        axes[2].legend([line], [line.get_label()], loc="best", fontsize="small")
    return _finish(fig, axes, "Singularity indices", items, title, path, legend=True)


def plot_sub_displacements(
    results: Result | Sequence[Result],
    path: str | Path | None = None,
    *,
    labels: Sequence[str] | None = None,
    log: bool = False,
    title: str | None = None,
) -> Figure:
    """Norms of the three sub-displacements of eq. (4.10) over time (thesis Fig. 6.10).

    One subplot per sub-displacement — task ``J⁺Tt``, joint-limit ``J⁺(1−T)J h_w`` and
    singularity ``J⁺(1−T)J h_k`` — from ``Result.sub_norms`` ``(N, 3)`` [rad], summed over
    the iterations of each path point.

    Args:
        results: one result or several to overlay.
        path: where to save the figure; ``None``: do not save.
        labels: legend labels, one per result; default ``Result.method``.
        log: logarithmic y axes (zeros leave gaps).
        title: figure title.

    Returns:
        The figure: three axes, one line per result each.
    """
    items = _as_results(results)
    names = _labels(items, labels)
    for r in items:
        if np.shape(r.sub_norms) != (len(r), 3):
            raise InputError(
                f"{r.method}: sub_norms has shape {np.shape(r.sub_norms)}, expected ({len(r)}, 3)"
            )
    fig = _new_figure(3, height_per_row=2.0)
    axes = _grid(fig, 3, 1)
    for k, (ax, key) in enumerate(zip(axes, SUB_DISPLACEMENTS, strict=True)):
        for r, label in zip(items, names, strict=True):
            values = _finite(r.sub_norms[:, k])
            if log:
                values[values <= 0] = np.nan
            _line(ax, r.t, values, lw=1.2, label=label)
        ax.set_title(_SUB_TITLES.get(key, key), fontsize="medium", y=1.0)  # fixed: no title search
        ax.set_ylabel("[rad]")
        if log:
            ax.set_yscale("log")
    return _finish(fig, axes, "Sub-displacements (eq. 4.10)", items, title, path, legend=True)


# --------------------------------------------------------------------------- the set

#: File names of :func:`save_standard_plots`, in the order they are written.
STANDARD_PLOTS = ("joints", "joint_velocities", "indices", "sub_displacements")


def save_standard_plots(
    results: Result | Sequence[Result],
    out_dir: str | Path,
    *,
    prefix: str = "",
    omega_o: float | None = DEFAULT_OMEGA_O,
    revolute: ArrayLike | None = None,
    joint_names: Sequence[str] | None = None,
    labels: Sequence[str] | None = None,
) -> list[Path]:
    """Write the standard set of figures as PNG into ``out_dir``.

    Files: ``{prefix}joints.png``, ``{prefix}joint_velocities.png``, ``{prefix}indices.png``,
    ``{prefix}sub_displacements.png`` (byte-stable, see :func:`save_figure`).

    Args:
        results: one result or several to overlay.
        out_dir: output folder (created if missing).
        prefix: prepended to every file name.
        omega_o: threshold ω_o drawn on the ω_ps plot.
        revolute: boolean mask ``(n,)`` of revolute joints; default all revolute.
        joint_names: joint subplot titles.
        labels: legend labels, one per result.

    Returns:
        The paths written, in the order of :data:`STANDARD_PLOTS`.
    """
    out = Path(out_dir)
    common = {"labels": labels}
    joint_kw = {"revolute": revolute, "joint_names": joint_names, **common}
    makers = {
        "joints": lambda: plot_joints(results, **joint_kw),
        "joint_velocities": lambda: plot_joint_velocities(results, **joint_kw),
        "indices": lambda: plot_indices(results, omega_o=omega_o, **common),
        "sub_displacements": lambda: plot_sub_displacements(results, **common),
    }
    # one figure alive at a time (built, saved, dropped): the peak memory of one, not four
    return [save_figure(makers[name](), out / f"{prefix}{name}.png") for name in STANDARD_PLOTS]


# --------------------------------------------------------------------------- redundancy map


def _break_wraps(psi_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(ψ, index)`` with NaN inserted where ψ jumps by more than 180° between samples, so
    lines do not cross the map."""
    out = psi_deg.astype(float).copy()
    jumps = np.flatnonzero(np.abs(np.diff(out)) > 180.0)
    return np.insert(out, jumps + 1, np.nan), np.insert(
        np.arange(len(out), dtype=float), jumps + 1, np.nan
    )


def plot_redundancy_map(
    rmap,
    trajectories: dict[str, Result] | None = None,
    field: str = "limit_distance",
) -> Figure:
    """Draw one field of the map over path index × ψ [deg], with trajectories on top.

    Args:
        rmap: the map (:class:`twa_pin.planning.redundancy_map.RedundancyMap`).
        trajectories: ``{label: Result}`` whose ψ (:func:`trajectory_psi`) is drawn as a line.
        field: ``feasible``, ``limit_distance`` [rad], ``ps`` or ``mom``; infeasible cells grey.

    Returns:
        A ``matplotlib.figure.Figure`` (no pyplot state is touched).
    """
    data = rmap.field(field).astype(float)
    fig = Figure(figsize=(8, 4.5))
    ax = fig.add_subplot(1, 1, 1)
    ax.set_facecolor("0.8")
    step = 360.0 / len(rmap.psi)
    extent = (-0.5, data.shape[0] - 0.5, -step / 2, 360.0 - step / 2)
    masked = np.ma.masked_invalid(np.where(rmap.feasible, data, np.nan))
    image = ax.imshow(masked.T, origin="lower", aspect="auto", extent=extent, cmap="viridis")
    labels = {
        "feasible": "feasible",
        "limit_distance": "distance to limits [rad]",
        "ps": "ω_ps",
        "mom": "ω_mom",
    }
    fig.colorbar(image, ax=ax, label=labels[field])
    for label, res in (trajectories or {}).items():
        if len(res) != data.shape[0]:
            raise InputError(f"trajectory {label!r} has {len(res)} points, the map {data.shape[0]}")
        psi, idx = _break_wraps(np.degrees(trajectory_psi(rmap.robot, res)))  # [deg]
        ax.plot(idx, psi, lw=1.5, label=label)
    if trajectories:
        ax.legend(loc="upper right", fontsize="small")
    ax.set_xlabel("path point")
    ax.set_ylabel("ψ [deg]")
    ax.set_ylim(extent[2], extent[3])
    methods = " vs ".join(dict.fromkeys(r.method for r in (trajectories or {}).values()))
    context = " · ".join(x for x in (rmap.robot.name, rmap.path.name, methods) if x)
    ax.set_title(f"Redundancy map ({labels[field]}) — {context}")
    return fig


# --------------------------------------------------------------------------- clearance (#16)


def plot_clearance(
    report, path: str | Path | None = None, title: str | None = None, result: Result | None = None
) -> Figure:
    """Clearance against time: the smallest distance overall, robot ↔ scene, tool ↔ scene and
    self [mm] (top), and each scene object's (bottom); the margin dashed, the points in
    collision shaded red.

    Args:
        report: a :class:`twa_pin.workcell.report.ClearanceReport`.
        path: where to save the figure (optional).
        title: figure title.
        result: the trajectory measured, which names robot, path and method in the title.
    """
    fig = _new_figure(2, height_per_row=2.4)
    axes = list(fig.subplots(2, 1, sharex=True))
    t = np.asarray(report.t, dtype=float)
    for ax in axes:
        hits = np.asarray(report.colliding, dtype=bool)
        if hits.any():
            ax.fill_between(
                t,
                0,
                1,
                where=hits,
                color="red",
                alpha=0.15,
                transform=ax.get_xaxis_transform(),
                label="in collision",
            )
        ax.axhline(1000 * report.margin, color="orange", ls="--", lw=1, label="margin")
        ax.axhline(0.0, color="red", lw=0.8)
        ax.set_ylabel("distance [mm]")
    for name in ("overall", "robot", "tool", "self"):
        values = _finite(np.asarray(getattr(report, name), dtype=float))
        if np.any(np.isfinite(values)):
            axes[0].plot(t, 1000 * values, label=name, lw=1.8 if name == "overall" else 1.0)
    for name, values in report.per_object.items():
        v = _finite(np.asarray(values, dtype=float))
        if np.any(np.isfinite(v)):
            axes[1].plot(t, 1000 * v, label=name, lw=1.0)
    axes[1].legend(loc="best", fontsize="small")
    items = [] if result is None else [result]
    return _finish(fig, axes, "Clearance", items, title, path, legend=True)
