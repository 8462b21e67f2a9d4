"""Pictures: the states a general policy covers, shaded on the map (as the thesis' Figs. 7.12–7.18).

Needs the ``plot`` extra (matplotlib). Nothing in the pipeline imports this module.
"""

from __future__ import annotations

import os

import numpy as np

from .domain.maps import Cell, parse_map

__all__ = ["region_image", "save_region_plot"]


def region_image(map_text: str, where: dict, floor: int = 0) -> np.ndarray:
    """Per cell of one floor: -1 wall, -2 obstacle / trash, else the number of orientations (0–4) covered."""
    grid = parse_map(map_text, source="<policy>")
    cells = grid.cells[floor]
    img = np.zeros(cells.shape, dtype=float)
    img[cells == Cell.WALL] = -1
    img[(cells == Cell.OBSTACLE) | (cells == Cell.TRASH)] = -2
    for (x, y, o, f) in where:
        if f == floor:
            img[y, x] += 1
    return img


def save_region_plot(general, path: str | os.PathLike, *, title: str | None = None) -> None:
    """One panel per base policy: its map, with each cell shaded by how many of its four orientations are covered."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap

    maps = general.mappings
    fig, axes = plt.subplots(1, len(maps), figsize=(3.2 * len(maps), 3.6), squeeze=False)
    cmap = ListedColormap(["#8c6d46", "#303030", "#ffffff", "#d9e8f5", "#a6c8e6", "#5b9bd1", "#1f5f99"])
    for ax, m in zip(axes[0], maps):
        text = m.info.get("map_text")
        if text is None:
            ax.set_axis_off()
            continue
        img = region_image(text, [m.where[s] for s in m.h if s in m.where and m.h[s] != "goal"])
        ax.imshow(img, cmap=cmap, vmin=-2.5, vmax=4.5, interpolation="nearest")
        g = m.info.get("goal") or {}
        if "x" in g:
            ax.scatter([g["x"]], [g["y"]], marker="*", s=120, c="#e8a33d", edgecolors="black", linewidths=0.5, zorder=3)
        share = 100 * len(m.h) / max(1, m.info.get("states", len(m.h)))
        ax.set_title(f"{m.name}\n{len(m.h)} states ({share:.0f}%)", fontsize=8)
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle(title or f"states covered by the general policy ({len(general.states)} abstract states); "
                 "darker = more orientations", fontsize=9)
    fig.tight_layout(rect=(0, 0, 1, 0.88))
    fig.savefig(path, dpi=110)
    plt.close(fig)
