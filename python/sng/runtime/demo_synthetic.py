"""The synthetic demo scene (``scripts/demo.sh --synthetic``): no SUMO, no rendered camera.

A roundabout entered from the west and left by its third exit, with a car stopped on the exit
road, driven by the kinematic closed loop (sng.runtime.closed_loop) with the trajectories that
``sng_planner --lcm`` publishes, and a synthetic camera picture. Prints a driving score
(route completion x 0.6 per vehicle collision) and the mean PDM score of the plans (drivable area
= route +/- 4 m, EP against the plan itself). The default demo (sng.runtime.demo) runs the SUMO
world instead; this scene stays as an explicit option for a machine without the world's maps.
"""

from __future__ import annotations

import argparse
import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import sng
from sng import _collision as C
from sng import bus
from sng import sample as S
from sng.eval import handmade
from sng.eval.pdm import PdmScorer
from sng.runtime import messages
from sng.runtime.closed_loop import ClosedLoop, Run, Scenario
from sng.vehicle import EGO


def default_scenario() -> Scenario:
    xy, man = handmade.roundabout_third_exit(cx=40.0, radius_m=20.0)
    # a car stopped on the exit road, 45 m past the ring
    car = handmade.stopped_car(40.0, 20.0 + 45.0, object_id=7)
    car[0, S.OBJ_YAW] = math.pi / 2
    length = 10.0 + 1.5 * math.pi * 20.0 + 60.0
    return Scenario("roundabout, third exit, stopped car on the exit road", xy, man,
                    (10.0, 0.0, 0.0, 6.0), length / 6.0 + 6.0, objects=car)


def driving_score(run: Run) -> tuple[float, float, int]:
    """(driving score, route completion, vehicle collisions)."""
    xy = run.scenario.route_xy
    cum = handmade.arc_length(xy)
    s = [m.sng.route_s for m in run.steps if m.sng is not None and m.sng.valid]
    # completion: progress to just behind the stopped car counts as the whole drivable route
    blocked_s = cum[-1]
    for o in run.scenario.objects:
        d = np.hypot(xy[:, 0] - o[S.OBJ_X], xy[:, 1] - o[S.OBJ_Y])
        blocked_s = min(blocked_s, cum[int(np.argmin(d))] - o[S.OBJ_LENGTH] / 2 - EGO.length_m)
    start = s[0] if s else 0.0
    completion = min(1.0, max(0.0, (max(s) - start) / (blocked_s - start))) if s else 0.0
    hits = set()
    for step in run.steps:
        x, y, yaw, _ = step.ego
        off = EGO.rear_axle_to_center_m
        ego = C.Box2(x=x + off * math.cos(yaw), y=y + off * math.sin(yaw), yaw=yaw,
                     length=EGO.length_m, width=EGO.width_m)
        for o in run.objects_at(step.t):
            if C.BoxesOverlap(ego, C.Box2(x=o[S.OBJ_X], y=o[S.OBJ_Y], yaw=o[S.OBJ_YAW],
                                          length=o[S.OBJ_LENGTH], width=o[S.OBJ_WIDTH])):
                hits.add(int(o[S.OBJ_ID]))
    return completion * 0.6 ** len(hits), completion, len(hits)


def pdm_scores(run: Run) -> np.ndarray:
    """PDMS of every valid plan of the run against its scene (objects at constant velocity)."""
    polygon = handmade.corridor(run.scenario.route_xy, 4.0)
    scorer = PdmScorer()
    out = []
    for k, step in enumerate(run.steps):
        if not step.trajectory.valid:
            continue
        x, y, yaw, v = step.ego
        scene = handmade.route_scene(f"demo@{k}", run.scenario.route_xy,
                                     run.scenario.maneuvers, (x, y, yaw), v,
                                     run.objects_at(step.t), drivable_area=[polygon])
        plan = messages.trajectory_poses(step.trajectory)[:, :3]
        out.append(float(scorer.score(scene, plan).pdms[0]))
    return np.array(out)


def png_strip(run: Run, path: Path, model_name: str) -> None:
    import matplotlib  # optional heavy dependency (~0.5 s): imported where a figure is drawn

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    picks = np.linspace(0, len(run.steps) - 1, 5).astype(int)
    fig, axes = plt.subplots(1, 5, figsize=(20, 4.4))
    status_color = {sng.trajectory_t.STATUS_OK: "tab:green",
                    sng.trajectory_t.STATUS_FALLBACK_BRAKE: "tab:orange"}
    ego = run.ego
    for ax, k in zip(axes, picks):
        step = run.steps[k]
        xy = run.scenario.route_xy
        ax.plot(xy[:, 0], xy[:, 1], color="0.75", lw=8, solid_capstyle="round")
        ax.plot(xy[:, 0], xy[:, 1], color="0.5", lw=0.8, ls="--")
        ax.plot(ego[: k + 1, 0], ego[: k + 1, 1], color="tab:blue", lw=1.5)
        for o in run.objects_at(step.t):
            c, s = math.cos(o[S.OBJ_YAW]), math.sin(o[S.OBJ_YAW])
            hl, hw = o[S.OBJ_LENGTH] / 2, o[S.OBJ_WIDTH] / 2
            corners = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw], [hl, hw]])
            ax.fill(o[S.OBJ_X] + c * corners[:, 0] - s * corners[:, 1],
                    o[S.OBJ_Y] + s * corners[:, 0] + c * corners[:, 1], color="tab:red")
        world = messages.trajectory_world(step.trajectory)
        color = status_color.get(step.trajectory.status, "tab:gray")
        ax.plot(world[:, 0], world[:, 1], "o-", color=color, ms=3)
        ax.plot(*step.ego[:2], "s", color="tab:blue")
        text = step.sng.text if step.sng is not None else ""
        ax.set_title(f"t={step.t:.1f} s, {step.ego[3]:.1f} m/s\n{text}", fontsize=8)
        ax.set_xlim(step.ego[0] - 35, step.ego[0] + 35)
        ax.set_ylim(step.ego[1] - 35, step.ego[1] + 35)
        ax.set_aspect("equal")
        ax.tick_params(labelsize=6)
    fig.suptitle(f"sng_planner closed loop, model {model_name}: plan green = OK, orange = "
                 "fallback braking, red = stopped car", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def run_synthetic(model: Path, out: Path, port: int) -> int:
    """The synthetic scene with the planner running `model`; outputs under `out`."""
    args = argparse.Namespace(out=out, model=model, port=port)
    args.out.mkdir(parents=True, exist_ok=True)
    bus.ensure_multicast_route()
    url = bus.test_url(args.port)
    log = args.out / "demo.lcmlog"
    cfg = args.out / "planner.cfg"
    cfg.write_text(f"lcm_url = {url}\nrate_hz = 10\n")
    logger = subprocess.Popen([bus.lcm_tool("lcm-logger"), "--lcm-url", url, "--force",
                               "--quiet", str(log)])
    planner = subprocess.Popen([str(sng.build_dir() / "bin" / "sng_planner"), "--lcm",
                                "--config", str(cfg), "--model", str(model)],
                               stdout=subprocess.PIPE, stderr=sys.stderr, text=True)
    try:
        line = planner.stdout.readline()
        if "ready" not in line:
            print(f"demo: the planner did not start (exit {planner.wait()})", file=sys.stderr)
            return 1
        print(line.strip())
        scenario = default_scenario()
        print(f"demo: {scenario.name}, {scenario.duration_s:.0f} s simulated")
        t0 = time.monotonic()
        run = ClosedLoop(url, handmade.synthetic_camera_image(), dt_s=0.1).run(scenario)
        wall = time.monotonic() - t0
    finally:
        planner.send_signal(signal.SIGINT)
        planner.wait(10)
        logger.send_signal(signal.SIGINT)
        logger.wait(10)
    ds, completion, hits = driving_score(run)
    pdms = pdm_scores(run)
    statuses = run.statuses()
    png = args.out / "demo_strip.png"
    png_strip(run, png, model.name)
    print(f"demo: {len(run.steps)} cycles in {wall:.1f} s wall; "
          f"{statuses.count(sng.trajectory_t.STATUS_OK)} OK, "
          f"{statuses.count(sng.trajectory_t.STATUS_FALLBACK_BRAKE)} fallback braking, "
          f"{sum(1 for s in run.steps if not s.trajectory.valid)} invalid")
    print(f"driving score {100 * ds:.1f} (route completion {100 * completion:.1f} %, "
          f"{hits} vehicle collisions)")
    if len(pdms):
        print(f"PDM score {100 * pdms.mean():.1f} (mean over {len(pdms)} plans)")
    print(f"LCM log: {log}  (open it: scripts/lcm-spy, then lcm-logplayer {log})")
    print(f"PNG strip: {png}")
    return 0

