"""``sng-log plot``: PNGs of speed, acceleration, jerk, lateral offset to the route, the planner's
status timeline, who drove each plan (model, guard, brake, none) and its cycle time, over the
log's time (seconds from its first event)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from sng.log.reader import Log
from sng.log.summary import STATUS_NAMES
from sng.runtime import messages

PLOTS = ("speed", "acceleration", "jerk", "lateral_offset", "status", "driver",
         "cycle_time")
DRIVER_COLOURS = {"model": "tab:green", "guard": "tab:blue", "brake": "tab:orange",
                  "none": "tab:red"}


def _ego_series(log: Log) -> dict[str, np.ndarray]:
    ego = log.messages.get("ego_state", [])
    t_log = np.array([log.rel_s(t) for t, _ in ego])
    u = np.array([m.utime for _, m in ego], dtype=float) * 1e-6
    # derivatives over the state's own time where it increases, else over the log's
    t_d = u if len(u) > 1 and np.all(np.diff(u) > 0) else t_log
    vx = np.array([m.vx for _, m in ego])
    ax = np.array([m.ax for _, m in ego])
    return {"t": t_log, "t_d": t_d, "vx": vx, "vy": np.array([m.vy for _, m in ego]), "ax": ax,
            "pose": np.array([[m.x, m.y, m.yaw] for _, m in ego]).reshape(-1, 3),
            "log_us": np.array([t for t, _ in ego], dtype=np.int64)}


def _derivative(t: np.ndarray, v: np.ndarray) -> np.ndarray:
    if len(t) < 3:
        return np.full(len(t), np.nan)
    return np.gradient(v, t)


def lateral_offsets(log: Log, ego: dict[str, np.ndarray]) -> np.ndarray:
    """[m] signed offset of each ego state from the route held at its time (left positive), by
    the SNG core's Localize (the node's own localisation); NaN before the first route."""
    from sng import core

    routes = log.messages.get("route", [])
    out = np.full(len(ego["t"]), np.nan)
    if not routes:
        return out
    r_times = np.array([t for t, _ in routes], dtype=np.int64)
    built: dict[int, object] = {}
    s_hint = None
    last_key = None
    for i, (t_us, pose) in enumerate(zip(ego["log_us"], ego["pose"])):
        k = int(np.searchsorted(r_times, t_us, side="right")) - 1
        if k < 0 or not np.all(np.isfinite(pose)):
            continue
        msg = routes[k][1]
        key = (msg.route_id, msg.utime)
        if key not in built:
            try:
                built[key] = core.Route(np.stack([msg.x, msg.y], 1),
                                        [[m.s, m.action, m.hint, m.roundabout_exit]
                                         for m in msg.maneuvers])
            except (ValueError, RuntimeError):
                built[key] = None
        route = built[key]
        if route is None:
            continue
        if key != last_key:
            s_hint, last_key = None, key
        try:
            loc = core.Localize(route, pose, s_hint)
        except ValueError:
            continue
        s_hint = loc.s
        out[i] = loc.lateral_offset
    return out


def plot_all(log: Log, out_dir: str | Path) -> list[Path]:
    """Writes PLOTS as <out_dir>/<name>.png; returns the paths written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    ego = _ego_series(log)
    written = []

    def save(fig, name: str) -> None:
        path = out_dir / f"{name}.png"
        fig.savefig(path, dpi=100, bbox_inches="tight")
        plt.close(fig)
        written.append(path)

    def axes(title: str, ylabel: str):
        fig, ax = plt.subplots(figsize=(9, 3.2))
        ax.set_title(f"{title} ({log.path.name})")
        ax.set_xlabel("log time [s]")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        return fig, ax

    accel_from_speed = _derivative(ego["t_d"], ego["vx"])
    has_ax = len(ego["ax"]) and bool(np.any(ego["ax"] != 0))
    fig, ax = axes("speed", "[m/s]")
    ax.plot(ego["t"], ego["vx"], label="ego vx")
    ax.plot(ego["t"], np.hypot(ego["vx"], ego["vy"]), lw=0.8, ls="--", label="|v|")
    ax.legend(loc="best")
    save(fig, "speed")

    fig, ax = axes("acceleration", "[m/s^2]")
    if has_ax:
        ax.plot(ego["t"], ego["ax"], label="ego ax (reported)")
    ax.plot(ego["t"], accel_from_speed, lw=0.8, label="d vx / dt")
    ax.legend(loc="best")
    save(fig, "acceleration")

    fig, ax = axes("jerk", "[m/s^3]")
    accel = ego["ax"] if has_ax else accel_from_speed
    ax.plot(ego["t"], _derivative(ego["t_d"], accel),
            label="d ax / dt" if has_ax else "d^2 vx / dt^2")
    ax.legend(loc="best")
    save(fig, "jerk")

    fig, ax = axes("lateral offset to the route", "[m], left positive")
    ax.plot(ego["t"], lateral_offsets(log, ego), label="ego vs route_t (SNG core Localize)")
    sng_msgs = [(log.rel_s(t), m.lateral_offset) for t, m in log.messages.get("sng", [])
                if m.valid]
    if sng_msgs:
        st, so = zip(*sng_msgs)
        ax.plot(st, so, ".", ms=3, label="sng_t.lateral_offset (the node's)")
    ax.legend(loc="best")
    save(fig, "lateral_offset")

    fig, ax = axes("planner status", "")
    trajs = log.messages.get("trajectory", [])
    codes = sorted(STATUS_NAMES)
    if trajs:
        t = np.array([log.rel_s(tt) for tt, _ in trajs])
        s = np.array([int(m.status) for _, m in trajs])
        valid = np.array([bool(m.valid) for _, m in trajs])
        ax.scatter(t[valid], s[valid], s=8, c="tab:green", label="valid")
        ax.scatter(t[~valid], s[~valid], s=8, c="tab:red", label="invalid")
        ax.legend(loc="best")
    ax.set_yticks(codes, [STATUS_NAMES[c] for c in codes])
    save(fig, "status")

    fig, ax = axes("who drove", "")
    if trajs:
        who = [messages.driver(m) for _, m in trajs]
        for k, d in enumerate(messages.DRIVERS):
            mask = np.array([w == d for w in who])
            ax.scatter(t[mask], np.full(int(mask.sum()), k), s=8, c=DRIVER_COLOURS[d],
                       label=f"{d} {int(mask.sum())}")
        ax.legend(loc="best")
    ax.set_yticks(range(len(messages.DRIVERS)), list(messages.DRIVERS))
    save(fig, "driver")

    fig, ax = axes("planner cycle time", "[ms]")
    st = log.messages.get("status", [])
    if st:
        t = np.array([log.rel_s(tt) for tt, _ in st])
        ax.plot(t, [m.cycle_ms for _, m in st], label="cycle")
        model = [next((ms for n, ms in zip(m.stage_names, m.stage_ms) if n == "model"),
                      math.nan) for _, m in st]
        ax.plot(t, model, lw=0.8, label="model stage")
        ax.set_yscale("log")
        ax.legend(loc="best")
    save(fig, "cycle_time")
    return written
