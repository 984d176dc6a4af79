"""The README main job: the SUMO world and the C++ planner with the shipped model, over LCM.

    bash scripts/demo.sh [--route roundabout3_r4] [--max-seconds 90] [--out runs/demo]
                         [--model models/sng_vla_tiny.pt] [--synthetic]   (``make demo``)

The world is ``sng.world.closed_loop.ClosedLoopWorld`` (SUMO traffic, rendered front camera) on one
route of the evaluation's default suite; by default ``roundabout3_r4``: 182 m on roundabout town 3
towards a roundabout entered about 150 m after the start and left by its first exit (TBT "enter the
roundabout and take the first exit"), with 30 SUMO vehicles around. (``roundabout2_r1``, a third
exit, was the default until the world's map fixes changed town 2; the shipped model now leaves that
route within 10 s.) The planner is the real binary ``sng_planner --lcm`` running
``models/sng_vla_tiny.pt``; ``sng.runtime.eval_planner.CppPlanner`` publishes the world's sensors to
it over LCM (the demo's own URL) and the evaluation's ``sng.eval.closed_loop.run_route`` drives the
world with the trajectories it publishes, replanning at 2 Hz. ``lcm-logger`` records every channel
on that URL.

Printed: the closed-loop metrics of the route (Driving Score = route completion x infraction
penalties, infractions, comfort), the PDM score of every plan measured NAVSIM-style (objects'
futures = what the world did next, non-reactive; EP against the PDM-Closed reference,
``ReferencePlanner.score_with_reference``), navigation following of the plans, and the
planner's status counts. Left under ``--out``: ``demo.lcmlog`` (``scripts/lcm-spy`` and
``lcm-logplayer``), ``demo_strip.png`` (bird's-eye view with route, plan and traffic beside the
front camera, a few frames), ``demo.mp4`` (every plan, 4 frames/s; ``demo.avi`` when the mp4
codec is missing) and ``demo.json`` (the numbers).

A missing model stops the demo with the command that makes it; no other model stands in.
``--synthetic`` runs the older kinematic scene without SUMO (sng.runtime.demo_synthetic).
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

import sng
from sng import bus
from sng.runtime import messages

DEFAULT_ROUTE = "roundabout3_r4"
DEFAULT_PORT = 7667 + 11
MODEL_COMMAND = ("cd python && PYTHONPATH=$PWD ../.venv/bin/python ship.py "
                 "--config configs/sng_vla_tiny.yaml")
STRIP_FRAMES = 5
VIDEO_FPS = 4.0
BEV_PX, BEV_RANGE_M = 256, 64.0


@dataclass
class Frame:
    """One replanning cycle as the planner saw it and answered."""

    t: float
    scene: object                 # sng.eval.scene.Scene (no future)
    plan: np.ndarray              # (8, 3) ego frame
    valid: bool
    status: int
    reason: str
    driver: str                   # who drove: model, guard, brake, none (messages.driver)
    text: str                     # the TBT sentence the node computed
    picture: bytes                # JPEG of the composite frame (bird's-eye + camera)


class RecordingPlanner:
    """CppPlanner plus what the demo shows: the node's trajectory status and SNG per cycle, the
    scene, and a picture of each frame (the world is bound by run_route through bind_world)."""

    privileged = False
    needs_image = True

    def __init__(self, inner) -> None:
        self.inner = inner
        self.name = inner.name
        self.cameras = inner.cameras   # the world renders what the node's model reads
        self.frames: list[Frame] = []
        self._traj: dict[int, object] = {}
        self._sng: dict[int, object] = {}
        self.raster = None
        # CppPlanner runs the node with the documented default channel names
        inner.lc.subscribe("TRAJECTORY", self._on_traj)
        inner.lc.subscribe("SNG", self._on_sng)

    def _on_traj(self, _channel: str, data: bytes) -> None:
        m = sng.trajectory_t.decode(data)
        self._traj.setdefault(m.ego_state_utime, m)

    def _on_sng(self, _channel: str, data: bytes) -> None:
        m = sng.sng_t.decode(data)
        self._sng.setdefault(m.ego_state_utime, m)

    def bind_world(self, world) -> None:
        """The inner CppPlanner's per-route state (counts, noise, utimes) starts again too."""
        self.inner.bind_world(world)
        self.raster = world.cache.raster(world.spec.map_path)

    def plan(self, observation) -> np.ndarray:
        from sng.geometry import ego_to_world

        plan = self.inner.plan(observation)
        u = self.inner._utime
        deadline = time.monotonic() + 2.0
        while (u not in self._sng or u not in self._traj) and time.monotonic() < deadline:
            self.inner.lc.handle_timeout(10)
        traj, sng_msg = self._traj.get(u), self._sng.get(u)
        self._traj = {k: v for k, v in self._traj.items() if k > u}
        self._sng = {k: v for k, v in self._sng.items() if k > u}
        scene = observation.scene
        text = sng_msg.text if sng_msg is not None else ""
        valid = bool(traj.valid) if traj is not None else False
        status = int(traj.status) if traj is not None else -1
        reason = traj.reason if traj is not None else "no trajectory received"
        who = messages.driver(traj) if traj is not None else "none"
        view = FrameView(float(observation.t_s), scene.ego_pose, float(scene.ego_state[0]),
                         scene.objects, scene.route_xy, observation.images.get("front"))
        picture = composite(self.raster, view, ego_to_world(plan, scene.ego_pose), text,
                            status, valid, who, reason if who in ("guard", "brake") else "")
        _, jpg = cv2.imencode(".jpg", cv2.cvtColor(picture, cv2.COLOR_RGB2BGR))
        self.frames.append(Frame(view.t_s, scene, plan, valid, status, reason, who, text,
                                 jpg.tobytes()))
        return plan


STATUS_NAMES = {getattr(sng.trajectory_t, k): k[len("STATUS_"):]
                for k in dir(sng.trajectory_t) if k.startswith("STATUS_")}


DRIVER_RGB = {"model": (60, 220, 60), "guard": (80, 170, 255), "brake": (255, 160, 0),
              "none": (255, 60, 60)}


@dataclass
class FrameView:
    """What a composite frame shows of one planning cycle (the demo's observation or a log's
    messages)."""

    t_s: float                        # [s] time shown in the header
    ego_pose: np.ndarray              # (3,) world x, y, yaw of the rear axle
    speed_mps: float                  # NaN when unknown (a log without an ego state yet)
    objects: np.ndarray               # (O, 10) Sample.objects rows, world frame
    route_xy: np.ndarray | None       # (P, 2) world route, None when none arrived
    image_front: np.ndarray | None    # RGB of the front camera, None: a black picture


def composite(raster, obs: FrameView, plan_world: np.ndarray, text: str, status: int,
              valid: bool, driver: str | None = None, note: str = "") -> np.ndarray:
    """Bird's-eye view (ego heading up; route blue, traffic red, ego green, plan yellow)
    beside the front camera, with the time, speed, status, who drove (model green, guard blue,
    brake orange, none red; ``driver`` None: from the status alone), the TBT sentence and a
    ``note`` (the reason of a guard or brake plan)."""
    from sng.world.render import render_bev

    bev = render_bev(raster, obs.ego_pose, obs.objects, size_px=BEV_PX, range_m=BEV_RANGE_M,
                     route_xy=obs.route_xy, future_world=plan_world)
    cam = obs.image_front
    if cam is None:
        cam = np.zeros((BEV_PX, 2 * BEV_PX, 3), np.uint8)
    cam = cv2.resize(cam, (round(cam.shape[1] * BEV_PX / cam.shape[0]), BEV_PX),
                     interpolation=cv2.INTER_AREA)
    img = np.ascontiguousarray(np.concatenate([bev, cam], axis=1))
    if driver is None:
        driver = ("none" if not valid else "model" if status == sng.trajectory_t.STATUS_OK
                  else "brake")
    colour = DRIVER_RGB.get(driver, (255, 160, 0))
    head = (f"t={obs.t_s:5.1f} s  v={obs.speed_mps:4.1f} m/s  {driver.upper()} drove  "
            f"{STATUS_NAMES.get(status, str(status))}{'' if valid else ' (invalid)'}")
    lines = [(head, colour), (text[:90], (255, 255, 255))]
    if note:
        lines.append((note[:90], colour))
    draw_text_lines(img, lines, (BEV_PX + 6, 18))
    cv2.putText(img, "route blue, plan yellow, traffic red", (4, BEV_PX - 6),
                cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1, cv2.LINE_AA)
    return img


TEXT_FONT, TEXT_SCALE, TEXT_LINE_PX = cv2.FONT_HERSHEY_SIMPLEX, 0.45, 18
TEXT_BAND_ALPHA = 0.6   # darkening of the band behind the text lines (0 none, 1 black)


def draw_text_lines(img: np.ndarray, lines: list[tuple[str, tuple[int, int, int]]],
                    org: tuple[int, int]) -> None:
    """Each (text, RGB colour) line once, TEXT_LINE_PX apart from the baseline `org` down, on a
    darkened band that makes it readable on any picture. (A black outline drawn as a thicker
    copy of the text does not lie under it: this OpenCV widens each glyph's advance with the
    thickness, so the two copies drift apart along the line.)"""
    x0, y0 = org
    sizes = [cv2.getTextSize(t, TEXT_FONT, TEXT_SCALE, 1) for t, _ in lines]
    width = max((w for (w, _), _ in sizes), default=0)
    ascent = max((h for (_, h), _ in sizes), default=0)
    top = max(0, y0 - ascent - 4)
    bottom = min(img.shape[0], y0 + TEXT_LINE_PX * (len(lines) - 1) + 6)
    left, right = max(0, x0 - 3), min(img.shape[1], x0 + width + 3)
    if lines and bottom > top and right > left:
        band = img[top:bottom, left:right]
        band[:] = (band.astype(np.float32) * (1.0 - TEXT_BAND_ALPHA)).astype(np.uint8)
    for k, (line, colour) in enumerate(lines):
        cv2.putText(img, line, (x0, y0 + TEXT_LINE_PX * k), TEXT_FONT, TEXT_SCALE, colour, 1,
                    cv2.LINE_AA)


def score_plans(frames: list[Frame]) -> dict:
    """PDM score (PDM-Closed reference) and navigation following of the valid plans."""
    from sng.eval.replans import score_replans

    out = score_replans([f.scene for f in frames], [f.plan for f in frames],
                        [f.valid for f in frames])
    out.pop("per_replan")
    return out


def write_strip(frames: list[Frame], path: Path) -> list[int]:
    """STRIP_FRAMES evenly spaced frames stacked top to bottom; returns their indices."""
    picks = sorted(set(np.linspace(0, len(frames) - 1, STRIP_FRAMES).astype(int).tolist()))
    rows = [cv2.imdecode(np.frombuffer(frames[k].picture, np.uint8), cv2.IMREAD_COLOR)
            for k in picks]
    cv2.imwrite(str(path), np.concatenate(rows, axis=0))
    return picks


def write_video(frames: list[Frame], out: Path) -> Path | None:
    """Every frame at VIDEO_FPS: mp4 (mp4v) when this OpenCV can write it, else MJPG avi."""
    first = cv2.imdecode(np.frombuffer(frames[0].picture, np.uint8), cv2.IMREAD_COLOR)
    size = (first.shape[1], first.shape[0])
    for name, fourcc in (("demo.mp4", "mp4v"), ("demo.avi", "MJPG")):
        path = out / name
        writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*fourcc), VIDEO_FPS, size)
        if not writer.isOpened():
            continue
        for f in frames:
            writer.write(cv2.imdecode(np.frombuffer(f.picture, np.uint8), cv2.IMREAD_COLOR))
        writer.release()
        if path.exists() and path.stat().st_size > 0:
            return path
    return None


def find_route(name: str):
    from sng.eval.closed_loop import SUITES

    for suite in ("default", *sorted(SUITES)):  # the default suite's spec first
        for spec in SUITES[suite]:
            if spec.name == name:
                return spec
    known = sorted({s.name for suite in SUITES.values() for s in suite})
    raise ValueError(f"--route: unknown route {name!r}; known: {known}")


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=sng.REPO_ROOT / "runs" / "demo",
                    help="output folder (log, strip, video, demo.json)")
    ap.add_argument("--model", type=Path, default=sng.REPO_ROOT / "models" / "sng_vla_tiny.pt",
                    help="exported TorchScript model the node runs")
    ap.add_argument("--route", default=DEFAULT_ROUTE,
                    help="a route of sng.eval.closed_loop.SUITES (default: %(default)s)")
    ap.add_argument("--max-seconds", type=float, default=None,
                    help="simulated seconds at most (default: the route's own limit)")
    ap.add_argument("--maps", type=Path, default=None,
                    help="folder of generated maps (default: OUT/maps; built when missing)")
    ap.add_argument("--port", type=int, default=DEFAULT_PORT, help="UDP port of the LCM URL")
    ap.add_argument("--threads", type=int, default=1, help="libtorch threads of the planner")
    ap.add_argument("--no-guard", dest="guard", action="store_false",
                    help="run the node with guard_enabled = false (the model alone)")
    ap.add_argument("--synthetic", action="store_true",
                    help="the kinematic scene without SUMO (sng.runtime.demo_synthetic)")
    args = ap.parse_args(argv)
    if args.max_seconds is not None and not (args.max_seconds > 0 and math.isfinite(
            args.max_seconds)):
        ap.error(f"--max-seconds: must be a positive number, got {args.max_seconds}")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if not args.model.exists():
        print(f"demo: the model {args.model} is missing. Make it with\n    {MODEL_COMMAND}\n"
              "(models/README.md), or pass --model FILE.", file=sys.stderr)
        return 2
    if args.synthetic:
        from sng.runtime.demo_synthetic import run_synthetic

        return run_synthetic(args.model, args.out, args.port)
    from dataclasses import asdict, replace

    from sng.eval.closed_loop import run_route
    from sng.runtime.eval_planner import CppPlanner

    try:
        spec = find_route(args.route)
    except ValueError as e:
        print(f"demo: {e}", file=sys.stderr)
        return 2
    if args.max_seconds is not None:
        spec = replace(spec, max_duration_s=min(spec.max_duration_s, args.max_seconds))
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    bus.ensure_multicast_route()
    url = bus.test_url(args.port)
    log = out / "demo.lcmlog"
    logger = subprocess.Popen([bus.lcm_tool("lcm-logger"), "--lcm-url", url, "--force",
                               "--quiet", str(log)])
    print(f"demo: route {spec.name} ({spec.map_kind} map {spec.map_seed}, scene seed "
          f"{spec.seed}, {spec.vehicles} vehicles, at most {spec.max_duration_s:.0f} s simulated)"
          f", planner sng_planner --lcm with {args.model}, LCM {url}", flush=True)
    t0 = time.monotonic()
    try:
        with CppPlanner(args.model, url=url, num_threads=args.threads,
                        guard=args.guard) as cpp:
            planner = RecordingPlanner(cpp)
            result = run_route(spec, planner, args.maps or out / "maps")
            invalid = cpp.invalid
    finally:
        logger.send_signal(2)
        try:
            logger.wait(10)
        except subprocess.TimeoutExpired:
            logger.kill()
    wall = time.monotonic() - t0
    frames = planner.frames
    if not frames:
        print("demo: the planner produced no plan", file=sys.stderr)
        return 1
    scores = score_plans(frames)
    strip = out / "demo_strip.png"
    picks = write_strip(frames, strip)
    video = write_video(frames, out)
    statuses = [f.status for f in frames]
    counts = {STATUS_NAMES.get(s, str(s)): statuses.count(s) for s in sorted(set(statuses))}
    drivers = {d: sum(f.driver == d for f in frames) for d in messages.DRIVERS}
    inf = {k: v for k, v in result.infractions.items() if v}
    pdm, nav = scores["pdm"], scores["navigation"]
    print(f"demo: {result.sim_time_s:.1f} s simulated in {wall:.1f} s wall "
          f"(world {result.world_wall_s:.1f} s, planner {result.planner_wall_s:.1f} s)")
    print(f"planner: {len(frames)} plans at 2 Hz: {counts}; {invalid} invalid; who drove: "
          + ", ".join(f"{d} {n}" for d, n in drivers.items())
          + f" (guard {'on' if args.guard else 'off'})")
    print(f"Driving Score {100 * result.driving_score:.1f}  route completion "
          f"{100 * result.completion:.1f} %  penalty {result.penalty:.2f}  infractions "
          f"{inf or 'none'}  (not at fault: {result.collisions_not_at_fault})  comfort "
          + (f"{100 * result.comfortness:.0f} %" if result.comfortness is not None else "-"))
    print(f"PDM score {100 * pdm['pdms']:.1f} over {scores['plans_scored']} plans (NC "
          f"{pdm['nc']:.2f}, DAC {pdm['dac']:.2f}, TTC {pdm['ttc']:.2f}, EP {pdm['ep']:.2f}, "
          f"C {pdm['c']:.2f}; PDM-Closed reference)")
    wrong = nav["wrong_branch_rate"]
    print(f"navigation: route adherence {100 * nav['route_adherence']:.1f} %, wrong branch "
          + (f"{100 * wrong:.0f} %" if math.isfinite(wrong) else "-")
          + f" of {nav['branches_decided']} decided, success {100 * nav['success_rate']:.1f} %")
    summary = {"route": spec.name, "model": str(args.model), "wall_s": wall,
               "closed_loop": {k: v for k, v in asdict(result).items() if k != "trajectory"},
               "plans": len(frames), "status_counts": counts, "driver_counts": drivers,
               "guard": args.guard, "invalid": invalid, **scores,
               "strip_frames": picks}
    (out / "demo.json").write_text(json.dumps(_finite(summary), indent=1, allow_nan=False))
    print(f"LCM log: {log}  (open: scripts/lcm-spy, then in another shell "
          f"lcm-logplayer --lcm-url '{url}' {log}; or plain lcm-logplayer {log} with lcm-spy "
          "on the default URL)")
    print(f"PNG strip: {strip}")
    print(f"video: {video}" if video else "video: no codec could write mp4 or avi here")
    print(f"numbers: {out / 'demo.json'}")
    return 0


def _finite(value):
    """JSON-ready copy: numpy scalars as Python numbers, NaN / inf (a metric with no sample,
    e.g. the wrong-branch rate with no branch decided) as null."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


if __name__ == "__main__":
    sys.exit(main())
