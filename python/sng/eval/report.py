"""Reports: JSON, a markdown table and plots (per-metric bars, a gallery of the worst scenes)."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np

from sng import collision
from sng.eval.scene import Scene
from sng.geometry import ego_to_world


def _clean(x):
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, (np.floating, float)):
        return None if not math.isfinite(float(x)) else float(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def write_json(path: Path, data: dict) -> None:
    path.write_text(json.dumps(_clean(data), indent=2, sort_keys=True))


def markdown_table(rows: dict[str, dict], columns: list[tuple[str, str, float]]) -> str:
    """rows: planner -> flat metrics; columns: (key, header, scale)."""
    head = "| planner | " + " | ".join(h for _, h, _ in columns) + " |"
    sep = "|---|" + "---|" * len(columns)
    lines = [head, sep]
    for name, m in rows.items():
        cells = []
        for key, _, scale in columns:
            v = m.get(key)
            cells.append("-" if v is None or (isinstance(v, float) and not math.isfinite(v))
                         else f"{v * scale:.2f}")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def bar_plot(path: Path, rows: dict[str, dict], keys: list[str], title: str) -> None:
    import matplotlib  # optional heavy dependency (~0.5 s): imported where a figure is drawn

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(rows)
    fig, ax = plt.subplots(figsize=(1.6 + 1.2 * len(keys), 3.2))
    width = 0.8 / max(len(names), 1)
    for i, name in enumerate(names):
        vals = [rows[name].get(k) or 0.0 for k in keys]
        ax.bar(np.arange(len(keys)) + i * width, vals, width, label=name)
    ax.set_xticks(np.arange(len(keys)) + 0.4 - width / 2, keys)
    ax.set_title(title)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def ego_marker(yaw_rad: float):
    """Matplotlib marker of the ego: the triangle ``^`` (its tip along +y) turned
    counter-clockwise so that its tip points along the heading ``yaw_rad``."""
    from matplotlib.markers import MarkerStyle  # optional heavy dependency, as in gallery
    from matplotlib.transforms import Affine2D

    return MarkerStyle("^", transform=Affine2D().rotate_deg(math.degrees(yaw_rad) - 90.0))


def file_stem(name: str) -> str:
    """``name`` (a planner's, e.g. ``model:sng_vla_tiny``) as a portable file-name part: every
    character other than a letter, digit, ``.``, ``_``, ``+`` or ``-`` becomes ``_`` (``:`` is
    not allowed in Windows file names and is the path separator of many tools)."""
    return re.sub(r"[^A-Za-z0-9._+-]", "_", name)


def bev_axes(ax, scene: Scene, plan: np.ndarray | None, simulated: np.ndarray | None,
             title: str, radius_m: float = 45.0) -> None:
    """Bird's-eye view: drivable area, lanes, route, objects now, expert, plan, simulated ego."""
    from matplotlib.patches import Polygon

    for poly in scene.drivable_area:
        ax.add_patch(Polygon(poly, closed=True, fc="0.88", ec="0.7", lw=0.5))
    for lane in scene.lanes:
        ax.plot(lane[:, 0], lane[:, 1], color="0.6", lw=0.5, ls="--")
    ax.plot(scene.route_xy[:, 0], scene.route_xy[:, 1], color="tab:green", lw=2, alpha=0.6,
            label="route")
    for obj in scene.objects:
        c = collision.BoxCorners(collision.Box2(*obj[:3], obj[3], obj[4]))
        ax.add_patch(Polygon(c, closed=True, fc="tab:blue", alpha=0.5))
    if scene.expert is not None:
        e = ego_to_world(scene.expert, scene.ego_pose)
        ax.plot(e[:, 0], e[:, 1], "k.-", lw=1, ms=3, label="expert")
    if plan is not None:
        p = ego_to_world(plan, scene.ego_pose)
        ax.plot(p[:, 0], p[:, 1], "o-", color="tab:red", ms=3, lw=1, label="plan")
    if simulated is not None:
        ax.plot(simulated[:, 0], simulated[:, 1], color="tab:orange", lw=1, label="simulated")
    x, y = scene.ego_pose[:2]
    ax.plot([x], [y], color="k", ls="none", marker=ego_marker(float(scene.ego_pose[2])), ms=7)
    ax.set_xlim(x - radius_m, x + radius_m)
    ax.set_ylim(y - radius_m, y + radius_m)
    ax.set_aspect("equal")
    ax.set_title(title, fontsize=7)
    ax.tick_params(labelsize=6)


def gallery(path: Path, scenes: list[Scene], plans: list[np.ndarray],
            simulated: list[np.ndarray], titles: list[str], columns: int = 4) -> None:
    import matplotlib  # optional heavy dependency (~0.5 s): imported where a figure is drawn

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(scenes)
    if n == 0:
        return
    rows = (n + columns - 1) // columns
    fig, axes = plt.subplots(rows, columns, figsize=(3.2 * columns, 3.2 * rows), squeeze=False)
    for ax in axes.flat[n:]:
        ax.axis("off")
    for ax, sc, p, s, t in zip(axes.flat, scenes, plans, simulated, titles):
        bev_axes(ax, sc, p, s, t)
    axes.flat[0].legend(fontsize=6, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
