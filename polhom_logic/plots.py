"""Pictures: the states a general policy covers, shaded on the map (as the thesis' Figs. 7.12–7.18).

Needs the ``plot`` extra (matplotlib). Every ``plot_*`` function returns a matplotlib
``Figure`` and takes ``ax=``/``axes=`` to draw into the caller's; the figures are made with
the object-oriented API, so the user's backend is never switched. The experiments call
the ``save_*`` forms.
"""

from __future__ import annotations

import os

import numpy as np

from .domain.grid.maps import Cell, parse_map
from .exceptions import ParameterError
from .reuse.evaluation import bootstrap_band

__all__ = ["region_image", "plot_regions", "plot_lattice_regions", "level_mappings", "save_region_plot", "plot_curves",
           "plot_performance_profiles", "save_performance_profiles",
           "save_curves_plot", "plot_lifelong", "save_lifelong_plot"]


def region_image(map_text: str, where: dict, floor: int = 0) -> np.ndarray:
    """Per cell of one floor: -1 wall, -2 obstacle / trash, else the number of orientations (0–4) covered.

    Parameters
    ----------
    map_text : str
        The map the states are on.
    where : iterable of tuple
        ``(x, y, o, floor)`` of the covered states.
    floor : int

    Returns
    -------
    ndarray of float, shape (height, width)

    Examples
    --------
    >>> from polhom_logic.domain import load_map
    >>> img = region_image(load_map("e1_two_rooms").text, [(2, 2, 0, 0), (2, 2, 1, 0)])
    >>> float(img[2, 2]), float(img[0, 0])
    (2.0, -1.0)
    """
    grid = parse_map(map_text, source="<policy>")
    cells = grid.cells[floor]
    img = np.zeros(cells.shape, dtype=float)
    img[cells == Cell.WALL] = -1
    img[(cells == Cell.OBSTACLE) | (cells == Cell.TRASH)] = -2
    for (x, y, o, f) in where:
        if f == floor:
            img[y, x] += 1
    return img


def _figure(figsize):
    # the object-oriented API: no pyplot, so the user's backend and pyplot's figure list are left alone
    from matplotlib.figure import Figure
    return Figure(figsize=figsize)


def _save(fig, path) -> None:
    """A figure laid out and written as PNG, the resolution of every picture the commands write."""
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def _figure_and_axes(ax, figsize):
    """``(figure, axes)``: the caller's axes and their figure, or a new figure of ``figsize`` with one axes."""
    if ax is not None:
        return ax.figure, ax
    fig = _figure(figsize)
    return fig, fig.subplots()


def plot_regions(general, *, axes=None, title: str | None = None):
    """Draw the states a general policy covers: one panel per base policy, each cell shaded by how many of its
    four orientations are covered, the goal starred.

    Parameters
    ----------
    general : GeneralPolicy
    axes : sequence of matplotlib Axes, optional
        One per base policy; by default a new figure with one row of panels.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
        The figure the panels are on. The user's backend is never changed.

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> fig = plot_regions(load_reach_door_skill())
    >>> len(fig.axes)                  # one panel per base policy
    2

    References
    ----------
    .. [1] S. Rajendran, "Autonomous abstraction of policies based on policy homomorphism",
       PhD thesis, UT Arlington, 2009, Figs. 7.12-7.18.
    """
    from matplotlib.colors import ListedColormap

    maps = general.mappings
    if axes is None:
        fig = _figure((3.2 * len(maps), 3.6))
        axes = fig.subplots(1, len(maps), squeeze=False)[0]
    else:
        axes = list(axes)
        if len(axes) != len(maps):
            raise ParameterError(f"axes: expected {len(maps)} axes (one per base policy), got {len(axes)}")
        fig = axes[0].figure
    cmap = ListedColormap(["#8c6d46", "#303030", "#ffffff", "#d9e8f5", "#a6c8e6", "#5b9bd1", "#1f5f99"])
    for ax, m in zip(axes, maps):
        text = m.info.get("map_text")
        if text is None:
            ax.set_axis_off()
            continue
        img = region_image(text, [m.where[s] for s in m.h if s in m.where and m.h[s] != "goal"])
        ax.imshow(img, cmap=cmap, vmin=-2.5, vmax=4.5, interpolation="nearest")
        g = m.info.get("goal") or {}
        if "x" in g:
            ax.scatter([g["x"]], [g["y"]], marker="*", s=120, c="#e8a33d", edgecolors="black", linewidths=0.5, zorder=3)
        mapped = sum(1 for b in m.h.values() if b != "goal")          # as GeneralPolicy.coverage counts them
        live = m.info.get("live_states") or m.info.get("states") or max(1, len(m.h))
        ax.set_title(f"{m.name}\n{mapped} of {live} states ({100 * mapped / live:.1f}%)", fontsize=8)
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle(title or f"states covered by the general policy ({len(general.states)} abstract states); "
                 "darker = more orientations", fontsize=9)
    return fig


def level_mappings(general) -> list[list]:
    """Per lattice level (0 = the top): each base policy's mapping at that level.

    At level ``k`` a policy's mapping is that of the deepest node of level at most ``k``
    that covers it (the states the skill decides for it with the nodes down to ``k``).

    Parameters
    ----------
    general : GeneralPolicy

    Returns
    -------
    list of list of PolicyMapping
        One row per level, one mapping per base policy.

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_lattice
    >>> rows = level_mappings(load_reach_door_lattice())
    >>> [[len(m.h) for m in row] for row in rows][0] < [[len(m.h) for m in row] for row in rows][1]
    True
    """
    return [[m for _, m in row] for row in _level_nodes(general)]


def _level_nodes(general) -> list[list[tuple]]:
    """:func:`level_mappings` with the node each mapping is from: ``(node id, mapping)``."""
    g = general.lattice()
    depth = max(d for _, d in g.nodes(data="level"))
    names = [m.name for m in general.mappings]
    out = []
    for k in range(depth + 1):
        row = []
        for nm in names:
            holders = [n for n, d in g.nodes(data=True) if d["level"] <= k and nm in d["policies"]]
            node = max(holders, key=lambda n: g.nodes[n]["level"])        # ties: the first found
            row.append((node, next(m for m in general.node(node).mappings if m.name == nm)))
        out.append(row)
    return out


class _Mappings:
    def __init__(self, mappings, states):
        self.mappings, self.states = mappings, states


def plot_lattice_regions(general, *, title: str | None = None):
    """The states each level of a skill's lattice covers: one row of :func:`plot_regions` panels per level.

    Parameters
    ----------
    general : GeneralPolicy
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> from polhom_logic.datasets import load_reach_door_lattice
    >>> fig = plot_lattice_regions(load_reach_door_lattice())     # two levels, two policies
    >>> len(fig.axes)
    4
    """
    rows = _level_nodes(general)
    fig = _figure((3.2 * len(general.mappings), 3.4 * len(rows)))
    grid = fig.subplots(len(rows), len(general.mappings), squeeze=False)
    for k, (axes, row) in enumerate(zip(grid, rows)):
        plot_regions(_Mappings([m for _, m in row], general.states), axes=axes)
        for ax, (node, _) in zip(axes, row):
            ax.set_title(f"level {k}, node {node}: " + ax.get_title(), fontsize=8)
    fig.suptitle(title or f"states covered at each level of the lattice ({len(general.decision_states)} abstract states); "
                 "each panel: the policy's deepest node at that level; darker = more orientations", fontsize=9)
    return fig


def save_region_plot(general, path: str | os.PathLike, *, title: str | None = None) -> None:
    """:func:`plot_regions` (or, for a skill with a lattice, :func:`plot_lattice_regions`) written to ``path`` (PNG).

    Parameters
    ----------
    general : GeneralPolicy
    path : str or os.PathLike
    title : str, optional

    Examples
    --------
    >>> import os, tempfile
    >>> from polhom_logic.datasets import load_reach_door_skill
    >>> with tempfile.TemporaryDirectory() as d:
    ...     save_region_plot(load_reach_door_skill(), os.path.join(d, "regions.png"))
    ...     os.path.getsize(os.path.join(d, "regions.png")) > 0
    True
    """
    fig = plot_lattice_regions(general, title=title) if general.levels else plot_regions(general, title=title)
    fig.tight_layout(rect=(0, 0, 1, 0.88 if not general.levels else 0.95))
    fig.savefig(path, dpi=110)


CONDITION_COLOURS = {"primitive": "#555555", "general": "#1f5f99", "general_bound": "#27ae60", "naive": "#c0392b",
                     "random": "#e67e22"}


def plot_curves(curves: dict, *, ax=None, title: str = ""):
    """Learning curves, the mean over runs with its 95% bootstrap band, per condition, with the optimal return and its 90% level.

    Curves evaluated from step 0 on the fine schedule (:func:`~polhom_logic.reuse.evaluation_schedule`)
    are drawn on a symmetric-log step axis, linear over the first 10,000 steps, so the
    first thousands of steps, where skills act, are as readable as the rest.

    Parameters
    ----------
    curves : dict of str to list of Curve
        Per condition, the curves of its runs (:func:`polhom_logic.reuse.smdp_q_learning`).
    ax : matplotlib Axes, optional
        Where to draw; by default a new figure.
    title : str

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import numpy as np
    >>> from polhom_logic.reuse import Curve
    >>> c = Curve(np.array([1.0, 2.0]), np.array([10.0, 90.0]), 100.0, -25.0)
    >>> fig = plot_curves({"primitive": [c, c]})
    >>> fig.axes[0].get_xlabel()
    'primitive steps'
    """
    fig, ax = _figure_and_axes(ax, (6.0, 3.8))
    for c, cs in curves.items():
        x = cs[0].steps
        R = np.array([k.returns for k in cs])
        lo, hi = bootstrap_band(R)
        ax.plot(x, R.mean(axis=0), label=f"{c} ({len(cs)} runs)", color=CONDITION_COLOURS.get(c))
        ax.fill_between(x, lo, hi, alpha=0.18, color=CONDITION_COLOURS.get(c))
    first = next(iter(curves.values()))[0]
    runs = [k for cs in curves.values() for k in cs]      # in a stochastic world each run has its own optimum
    ax.axhline(np.mean([k.optimal for k in runs]), ls=":", color="black", lw=0.8, label="optimal (mean over runs)")
    ax.axhline(np.mean([k.level(0.9) for k in runs]), ls="--", color="black", lw=0.5, label="90% of optimal")
    ax.set_xlabel("primitive steps")
    if len(first.steps) and first.steps[0] == 0 and first.steps[-1] > 20_000:
        ax.set_xscale("symlog", linthresh=10_000, linscale=1.0)
        ax.set_xlim(0, first.steps[-1])
    ax.set_ylabel("greedy return (mean, 95% interval)")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7, loc="lower right")
    return fig


def save_curves_plot(curves: dict, path: str | os.PathLike, *, title: str = "") -> None:
    """:func:`plot_curves` written to ``path`` (PNG).

    Parameters
    ----------
    curves : dict
        Condition name -> list of :class:`~polhom_logic.reuse.Curve`.
    path : str or os.PathLike
    title : str

    Examples
    --------
    >>> import os, tempfile
    >>> import numpy as np
    >>> from polhom_logic.reuse import Curve
    >>> c = Curve(np.array([1.0, 2.0]), np.array([10.0, 90.0]), 100.0, -25.0)
    >>> with tempfile.TemporaryDirectory() as d:
    ...     save_curves_plot({"primitive": [c]}, os.path.join(d, "curves.png"))
    ...     os.path.getsize(os.path.join(d, "curves.png")) > 0
    True
    """
    _save(plot_curves(curves, title=title), path)


def plot_performance_profiles(scores: dict, *, ax=None, title: str = ""):
    """Per condition, the share of runs whose normalised score is above τ, with its 95% band (a performance profile).

    Parameters
    ----------
    scores : dict of str to array
        Per condition, every run's normalised score (e.g. :meth:`~polhom_logic.reuse.Curve.auc` over every world).
    ax : matplotlib Axes, optional
    title : str

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import numpy as np
    >>> fig = plot_performance_profiles({"primitive": np.array([0.6, 0.7]), "general": np.array([0.95, 0.99])})
    >>> fig.axes[0].get_xlabel()
    'normalised AUC τ'
    """
    from .reuse.evaluation import performance_profile
    fig, ax = _figure_and_axes(ax, (5.0, 3.4))
    for c, x in scores.items():
        p = performance_profile(x)
        ax.plot(p["tau"], p["share"], label=f"{c} ({p['n']} runs)", color=CONDITION_COLOURS.get(c))
        ax.fill_between(p["tau"], p["low"], p["high"], alpha=0.18, color=CONDITION_COLOURS.get(c))
    ax.set_xlabel("normalised AUC τ")
    ax.set_ylabel("share of runs with AUC > τ")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
    return fig


def save_performance_profiles(scores: dict, path: str | os.PathLike, *, title: str = "") -> None:
    """:func:`plot_performance_profiles` written to ``path`` (PNG).

    Parameters
    ----------
    scores : dict of str to array
    path : str or os.PathLike
    title : str

    Examples
    --------
    >>> import os, tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     save_performance_profiles({"general": [0.9, 0.95]}, os.path.join(d, "profile.png"))
    ...     os.path.getsize(os.path.join(d, "profile.png")) > 0
    True
    """
    _save(plot_performance_profiles(scores, title=title), path)


def plot_lifelong(result: dict, *, title: str = ""):
    """A lifelong run over its curriculum: cumulative primitive steps to 90% with and without memory, and the store's size.

    Parameters
    ----------
    result : dict
        :func:`polhom_logic.experiments.lifelong.run_lifelong`'s result (or its ``results.json``).
    title : str

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> rows = [{"steps_to_90": 10.0, "steps_to_90_no_memory": 10.0, "budget": 50, "store": []},
    ...         {"steps_to_90": None, "steps_to_90_no_memory": 30.0, "budget": 50, "store": ["a"]}]
    >>> fig = plot_lifelong({"tasks": rows})
    >>> [ax.get_ylabel() for ax in fig.axes]
    ['cumulative primitive steps to 90%', 'skills stored']
    >>> rows[1].update(second_level={"clean": ["a"]}, steps_to_90=20.0, steps_to_90_first_level=None)
    >>> [line.get_label() for line in plot_lifelong({"tasks": rows}).axes[0].get_lines()][2]
    'memory, first level only (tasks offered a second level)'
    """
    rows = result["tasks"]
    x = np.arange(1, len(rows) + 1)

    def cum(key):          # a learner that never reached 90% counts its budget
        return np.cumsum([r[key] if r[key] is not None else r["budget"] for r in rows])
    fig = _figure((6.4, 4.6))
    top, bottom = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    top.plot(x, cum("steps_to_90"), marker=".", label="lifelong agent (memory)", color=CONDITION_COLOURS.get("general"))
    top.plot(x, cum("steps_to_90_no_memory"), marker=".", label="no memory (primitive actions)",
             color=CONDITION_COLOURS.get("primitive"))
    if any(r.get("second_level") for r in rows):     # the same memory without its second level, on the tasks offered one
        steps = [r["steps_to_90_first_level"] if r.get("second_level") else r["steps_to_90"] for r in rows]
        first = np.cumsum([v if v is not None else r["budget"] for v, r in zip(steps, rows)])
        top.plot(x, first, marker=".", linestyle="--", label="memory, first level only (tasks offered a second level)",
                 color="#8e44ad")
    top.set_ylabel("cumulative primitive steps to 90%")
    top.legend(fontsize=7, loc="upper left")
    top.set_title(title, fontsize=9)
    bottom.step(x, [len(r["store"]) for r in rows], where="mid", color="black")
    bottom.set_ylabel("skills stored")
    bottom.set_xlabel("tasks met")
    return fig


def save_lifelong_plot(result: dict, path: str | os.PathLike, *, title: str = "") -> None:
    """:func:`plot_lifelong` written to ``path`` (PNG).

    Parameters
    ----------
    result : dict
    path : str or os.PathLike
    title : str

    Examples
    --------
    >>> import os, tempfile
    >>> rows = [{"steps_to_90": 10.0, "steps_to_90_no_memory": 20.0, "budget": 50, "store": ["a"]}]
    >>> with tempfile.TemporaryDirectory() as d:
    ...     save_lifelong_plot({"tasks": rows}, os.path.join(d, "lifelong.png"))
    ...     os.path.getsize(os.path.join(d, "lifelong.png")) > 0
    True
    """
    _save(plot_lifelong(result, title=title), path)
