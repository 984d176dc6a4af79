"""Where a planner loses PDM score, by cause, and the samples to go and look at.

    rep = diagnose(scenes, result_by_scene, split_index, worst=10)   # see diagnose_planner
    rep["causes"]["dac"] -> {"samples": 12, "pdms_lost": 3.1, ...}; rep["worst"] -> rows

The loss 1 - PDMS of each sample is split over the sub-scores that caused it, so that the
causes add up to 100 - mean PDMS [points]. PDMS = NC x DAC x W with W = (5 TTC + 5 EP + 2 C) / 12
(docs/pdm_score.md), hence 1 - PDMS = (1 - NC x DAC) + NC x DAC x (1 - W):

- the multiplier's part (1 - NC x DAC) goes to ``nc`` when NC < 1 (``nc_static`` for NC 0.5,
  an at-fault hit of a static object), else to ``dac``;
- the rest, NC x DAC x (1 - W), to ``ttc``, ``ep`` and ``comfort`` in proportion to their
  weighted shortfalls (5 (1 - TTC), 5 (1 - EP), 2 (1 - C)) / 12.

Every sample that loses anything is also described where it failed (``describe``): the ego's
position and lane, and per cause what is near: NC / TTC the object it hits (id, class, centre
distance at the step), DAC the first corner off the drivable area (how far outside, the lane
nearest that corner and the sharpest turn of that lane's shape within KINK_REACH_M), EP the
ego's speed, its progress against the reference's and a red light or standing vehicle ahead,
comfort the signals out of their bounds. ``table`` renders the causes as markdown.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from shapely.geometry import LineString, Point, Polygon
from shapely.ops import unary_union

from sng import collision
from sng.comfort import ComfortBounds
from sng.eval.config import PdmConfig
from sng.eval.pdm import PdmResult
from sng.eval.scene import Scene
from sng.eval.simulation import center_boxes
from sng.geometry import project_points
from sng.sample import OBJ_CLASS, OBJ_ID

CAUSES = ("nc", "nc_static", "dac", "ttc", "ep", "comfort")
KINK_REACH_M = 15.0   # [m] lane shape searched for its sharpest turn around a DAC failure
AHEAD_M = 40.0        # [m] a red light or standing vehicle this far ahead explains lost EP
STANDING_MPS = 0.5    # [m/s] below this the ego counts as standing (EP details)
# names of Sample.traffic_lights' state column (0 red, 1 yellow, 2 green: sng.sample, no enum)
LIGHT_STATE_NAMES = ("red", "yellow", "green")


def _corners(box: np.ndarray) -> np.ndarray:
    """(4, 2) corners of a box (x, y, yaw, length, width) (sng.collision, C++)."""
    return np.asarray(collision.BoxCorners(collision.Box2(*map(float, box[:5]))))


@dataclass(frozen=True)
class Loss:
    """The PDMS one sample loses (0..1) per cause (CAUSES); ``total`` = 1 - PDMS."""

    parts: dict[str, float]

    @property
    def total(self) -> float:
        return float(sum(self.parts.values()))

    @property
    def main(self) -> str | None:
        """The cause with the largest share (None: nothing lost)."""
        best = max(self.parts.items(), key=lambda kv: kv[1])
        return best[0] if best[1] > 1e-9 else None


def split_loss(row: dict, config: PdmConfig | None = None) -> Loss:
    """The loss 1 - PDMS of one scored plan (a ``PdmResult.row``) split over CAUSES."""
    cfg = config or PdmConfig()
    nc, dac = float(row["nc"]), float(row["dac"])
    parts = dict.fromkeys(CAUSES, 0.0)
    mult = nc * dac
    if mult < 1.0:
        key = "dac" if nc >= 1.0 else "nc_static" if nc > 0.0 else "nc"
        parts[key] = 1.0 - mult
    total_w = cfg.ttc_weight + cfg.ep_weight + cfg.comfort_weight
    short = {"ttc": cfg.ttc_weight * (1.0 - float(row["ttc"])),
             "ep": cfg.ep_weight * (1.0 - float(row["ep"])),
             "comfort": cfg.comfort_weight * (1.0 - float(row["c"]))}
    if mult > 0.0:
        for k, v in short.items():
            parts[k] = mult * max(v, 0.0) / total_w
    return Loss(parts)


def lane_kink_deg(lane: np.ndarray, point: np.ndarray, reach_m: float = KINK_REACH_M) -> float:
    """[deg] the sharpest turn between consecutive segments of a lane shape (n, 2) at its
    vertices within reach_m of point (2,); 0 for a straight lane or fewer than 3 vertices."""
    lane = np.asarray(lane, float)
    if len(lane) < 3:
        return 0.0
    seg = np.diff(lane, axis=0)
    keep = np.linalg.norm(seg, axis=1) > 1e-6
    pts = np.concatenate([lane[:1], lane[1:][keep]])
    if len(pts) < 3:
        return 0.0
    seg = np.diff(pts, axis=0)
    heading = np.arctan2(seg[:, 1], seg[:, 0])
    turn = np.abs((np.diff(heading) + math.pi) % (2 * math.pi) - math.pi)   # at pts[1:-1]
    near = np.linalg.norm(pts[1:-1] - np.asarray(point, float)[None], axis=1) < reach_m
    return float(np.degrees(turn[near].max())) if near.any() else 0.0


def nearest_lane(scene: Scene, point: np.ndarray) -> tuple[int, float]:
    """(index into scene.lanes, distance [m]) of the lane centerline nearest point; (-1, inf)
    without lanes."""
    best, dist = -1, math.inf
    p = Point(float(point[0]), float(point[1]))
    for i, lane in enumerate(scene.lanes):
        if len(lane) < 2:
            continue
        d = LineString(lane).distance(p)
        if d < dist:
            best, dist = i, d
    return best, dist


def _lane_id(scene: Scene, i: int) -> str | None:
    return scene.lane_ids[i] if 0 <= i < len(scene.lane_ids) else None


def _drivable(scene: Scene):
    polys = []
    for p in scene.drivable_area:
        if len(p) >= 3:
            poly = Polygon(p)
            polys.append(poly if poly.is_valid else poly.buffer(0))
    return unary_union(polys) if polys else None


def dac_detail(scene: Scene, boxes: np.ndarray) -> dict:
    """The first simulated step (10 Hz) at which a corner of the ego box (T+1, 5) leaves the
    scene's drivable area: the corner, how far outside it is [m] (the drivable-area gap; and
    the largest over all steps), the lane nearest it and that lane shape's sharpest turn
    nearby."""
    area = _drivable(scene)
    if area is None:
        return {"note": "scene has no drivable area"}
    first, max_gap = None, 0.0
    for k, b in enumerate(boxes):
        corners = _corners(b)
        outside = [c for c in corners if not area.covers(Point(float(c[0]), float(c[1])))]
        if not outside:
            continue
        gaps = [area.distance(Point(float(c[0]), float(c[1]))) for c in outside]
        j = int(np.argmax(gaps))
        max_gap = max(max_gap, float(gaps[j]))
        if first is None:
            first = (k, np.asarray(outside[j], float), float(gaps[j]))
    if first is not None:
        k, corner, gap = first
        li, ld = nearest_lane(scene, corner)
        return {"step": k, "t_s": round(k * 0.1, 2), "corner": _xy(corner),
                "gap_m": round(gap, 3), "max_gap_m": round(max_gap, 3),
                "lane_id": _lane_id(scene, li), "lane_distance_m": round(ld, 2),
                "lane_kink_deg": round(lane_kink_deg(scene.lanes[li], corner), 1)
                if li >= 0 else None}
    return {"note": "no corner found outside (the scorer's polygons differ from shapely's by "
                    "rounding)"}


def object_detail(scene: Scene, boxes: np.ndarray, obj_boxes: np.ndarray,
                  step: int | None = None) -> dict:
    """The object whose box comes nearest the ego's (T+1, 5) boxes (at ``step`` when given,
    else over all steps): its id, class, the step, the centre and box distances [m], and
    whether it stands (speed <= 0.05 m/s at t = 0)."""
    if len(obj_boxes) == 0:
        return {"note": "no objects"}
    steps = [step] if step is not None and 0 <= step < len(boxes) else range(len(boxes))
    best = (math.inf, -1, -1)
    for k in steps:
        ego = Polygon(_corners(boxes[k]))
        for o in range(len(obj_boxes)):
            ob = obj_boxes[o, min(k, obj_boxes.shape[1] - 1)]
            if not np.all(np.isfinite(ob)):
                continue
            d = ego.distance(Polygon(_corners(ob)))
            if d < best[0]:
                best = (d, o, k)
    d, o, k = best
    if o < 0:
        return {"note": "no object present"}
    ob = obj_boxes[o, min(k, obj_boxes.shape[1] - 1)]
    speed0 = float(np.hypot(*scene.objects[o, 6:8]))
    return {"object_id": int(scene.objects[o, OBJ_ID]),
            "object_class": int(scene.objects[o, OBJ_CLASS]), "step": int(k),
            "t_s": round(k * 0.1, 2), "box_distance_m": round(float(d), 3),
            "centre_distance_m": round(float(np.hypot(*(ob[:2] - boxes[k, :2]))), 2),
            "object_xy": _xy(ob[:2]), "object_standing": speed0 <= 0.05,
            "object_speed_mps": round(speed0, 2)}


def ep_detail(scene: Scene, result: PdmResult, i: int, obj_boxes: np.ndarray) -> dict:
    """Why progress fell short: the ego's speed, progress vs the reference's, and a red light
    or a standing object on the route within AHEAD_M."""
    out = {"ego_speed_mps": round(scene.speed_mps, 2),
           "progress_m": round(float(result.progress_m[i]), 2),
           "reference_progress_m": None if result.reference_progress_m is None
           else round(float(result.reference_progress_m), 2),
           "ego_standing": scene.speed_mps < STANDING_MPS}
    s_ego, _ = project_points(scene.ego_pose[None, :2], scene.route_xy)
    lights = scene.traffic_lights
    if len(lights):
        s, lat = project_points(lights[:, :2], scene.route_xy)
        ahead = (s > s_ego[0]) & (s < s_ego[0] + AHEAD_M) & (np.abs(lat) < 3.0)
        if ahead.any():
            j = int(np.argmin(np.where(ahead, s, np.inf)))
            out["light_ahead"] = {"state": LIGHT_STATE_NAMES[int(lights[j, 2])]
                                  if 0 <= int(lights[j, 2]) < 3 else "?",
                                  "distance_m": round(float(s[j] - s_ego[0]), 1)}
    if len(obj_boxes):
        xy = obj_boxes[:, 0, :2]
        ok = np.all(np.isfinite(xy), axis=1)
        if ok.any():
            s, lat = project_points(xy[ok], scene.route_xy)
            speed = np.hypot(scene.objects[ok, 6], scene.objects[ok, 7])
            ahead = (s > s_ego[0]) & (s < s_ego[0] + AHEAD_M) & (np.abs(lat) < 2.0)
            if ahead.any():
                j = int(np.argmin(np.where(ahead, s, np.inf)))
                out["vehicle_ahead"] = {
                    "object_id": int(scene.objects[ok][j, OBJ_ID]),
                    "distance_m": round(float(s[j] - s_ego[0]), 1),
                    "speed_mps": round(float(speed[j]), 2)}
    return out


def comfort_detail(signals: dict[str, np.ndarray], i: int,
                   bounds: ComfortBounds | None = None) -> dict:
    """The comfort signals of plan i out of NAVSIM's bounds: name -> the worst value."""
    b = bounds or ComfortBounds()
    limits = {"lon_accel": (b.min_lon_accel_mps2, b.max_lon_accel_mps2),
              "lat_accel": (-b.max_abs_lat_accel_mps2, b.max_abs_lat_accel_mps2),
              "jerk": (-b.max_abs_jerk_mps3, b.max_abs_jerk_mps3),
              "lon_jerk": (-b.max_abs_lon_jerk_mps3, b.max_abs_lon_jerk_mps3),
              "yaw_rate": (-b.max_abs_yaw_rate_radps, b.max_abs_yaw_rate_radps),
              "yaw_accel": (-b.max_abs_yaw_accel_radps2, b.max_abs_yaw_accel_radps2)}
    out = {}
    for name, (lo, hi) in limits.items():
        x = np.asarray(signals[name][i], float)
        bad = (x <= lo) | (x >= hi)
        if bad.any():
            k = int(np.argmax(np.where(bad, np.abs(x), -np.inf)))
            out[name] = {"value": round(float(x[k]), 3), "step": k,
                         "bound": hi if x[k] >= hi else lo}
    return out


def _xy(p) -> list[float]:
    return [round(float(p[0]), 2), round(float(p[1]), 2)]


def describe(scene: Scene, result: PdmResult, i: int, loss: Loss, obj_boxes: np.ndarray,
             config: PdmConfig | None = None) -> dict:
    """What is near where plan i of ``result`` (scored in ``scene``) loses points, per cause
    with a loss (the module docstring)."""
    cfg = config or PdmConfig()
    boxes = center_boxes(result.world_poses[i], cfg.ego)
    li, _ = nearest_lane(scene, scene.ego_pose[:2])
    out: dict = {"position": _xy(scene.ego_pose), "heading_deg":
                 round(math.degrees(float(scene.ego_pose[2])), 1),
                 "lane_id": _lane_id(scene, li), "speed_mps": round(scene.speed_mps, 2)}
    parts = loss.parts
    if parts["nc"] or parts["nc_static"]:
        step = int(result.first_collision_step[i])
        out["nc"] = object_detail(scene, boxes, obj_boxes, step if step >= 0 else None)
    if parts["dac"] or float(result.dac[i]) < 1.0:
        out["dac"] = dac_detail(scene, boxes)
    if parts["ttc"]:
        out["ttc"] = object_detail(scene, boxes, obj_boxes)
    if parts["ep"]:
        out["ep"] = ep_detail(scene, result, i, obj_boxes)
    if parts["comfort"]:
        out["comfort"] = comfort_detail(result.extra["comfort_signals"], i, cfg.comfort)
    return out


KINK_DEG = 20.0  # [deg] a lane-shape turn at least this sharp near a DAC failure is a "kink"


def subcause(cause: str, detail: dict) -> str:
    """A short label of what a cause's detail (``describe``) shows, to count samples by."""
    if cause in ("nc", "nc_static", "ttc"):
        if "object_id" not in detail:
            return "no object found"
        return "standing object" if detail["object_standing"] else "moving object"
    if cause == "dac":
        if "gap_m" not in detail:
            return "corner not located"
        if (detail.get("lane_kink_deg") or 0.0) >= KINK_DEG:
            return f"lane kink >= {KINK_DEG:g} deg"
        return "junction" if str(detail.get("lane_id") or "").startswith(":") else "lane edge"
    if cause == "ep":
        motion = "standing" if detail.get("ego_standing") else "moving"
        if detail.get("light_ahead", {}).get("state") in ("red", "yellow"):
            return f"{motion}, red/yellow light ahead"
        if "vehicle_ahead" in detail:
            return f"{motion}, vehicle ahead"
        return f"{motion}, nothing ahead"
    if cause == "comfort":
        return ", ".join(sorted(detail)) or "none out of bounds"
    return "other"


def diagnose_planner(name: str, scenes: list[Scene], results: list[PdmResult],
                     where: list[dict], worst: int = 10,
                     config: PdmConfig | None = None, obj_boxes: list[np.ndarray] | None = None
                     ) -> dict:
    """The report of one planner: results[i] scores its plan (row 0) in scenes[i]; where[i]
    says how to find the sample (split, sample index, ...). Causes with counts (samples that
    lose anything to the cause, and those where it is the largest share) and PDMS lost [points
    of the mean PDMS], and the ``worst`` samples described (``describe``)."""
    cfg = config or PdmConfig()
    if len(scenes) != len(results) or len(scenes) != len(where):
        raise ValueError(f"diagnose_planner: {len(scenes)} scenes, {len(results)} results, "
                         f"{len(where)} locations")
    n = len(scenes)
    losses = [split_loss(r.row(0), cfg) for r in results]
    causes = {}
    for c in CAUSES:
        lost = np.array([ls.parts[c] for ls in losses])
        causes[c] = {"samples": int((lost > 1e-9).sum()),
                     "main_cause_of": int(sum(ls.main == c for ls in losses)),
                     "pdms_lost": float(100.0 * lost.sum() / max(n, 1))}
    boxes_of = (lambda i: obj_boxes[i]) if obj_boxes is not None else (
        lambda i: scenes[i].object_boxes(cfg.tracker.dt_s, cfg.num_steps)[0])
    details: dict[int, dict] = {}
    for i, ls in enumerate(losses):
        if ls.total <= 1e-9:
            continue
        details[i] = describe(scenes[i], results[i], 0, ls, boxes_of(i), cfg)
        for c, v in ls.parts.items():
            if v <= 1e-9:
                continue
            label = subcause(c, details[i].get("nc" if c == "nc_static" else c, {}))
            sub = causes[c].setdefault("by_detail", {}).setdefault(
                label, {"samples": 0, "pdms_lost": 0.0})
            sub["samples"] += 1
            sub["pdms_lost"] += 100.0 * v / max(n, 1)
    pdms = np.array([float(r.pdms[0]) for r in results])
    order = np.argsort(pdms, kind="stable")
    rows = []
    for i in order[:worst]:
        if losses[i].total <= 1e-9:
            break
        rows.append({"scene_id": scenes[i].scene_id, **where[i],
                     "pdms": round(float(pdms[i]), 4),
                     **{k: round(float(v), 4) for k, v in results[i].row(0).items()
                        if k in ("nc", "dac", "ttc", "c", "ep")},
                     "lost": {k: round(v, 4) for k, v in losses[i].parts.items() if v > 1e-9},
                     "main_cause": losses[i].main,
                     **details[i]})
    return {"planner": name, "samples": n,
            "pdms": float(100.0 * pdms.mean()) if n else float("nan"),
            "pdms_lost": float(100.0 * (1.0 - pdms.mean())) if n else float("nan"),
            "causes": causes, "worst": rows}


def table(reports: list[dict]) -> str:
    """Markdown: one row per planner and cause (samples, main cause of, PDMS lost)."""
    lines = ["| planner | samples | PDMS | cause | samples hit | main cause of | PDMS lost |",
             "|---|---:|---:|---|---:|---:|---:|"]
    for rep in reports:
        first = True
        for c in sorted(CAUSES, key=lambda k: -rep["causes"][k]["pdms_lost"]):
            v = rep["causes"][c]
            head = (f"| {rep['planner']} | {rep['samples']} | {rep['pdms']:.2f} " if first
                    else "| | | ")
            lines.append(f"{head}| {c} | {v['samples']} | {v['main_cause_of']} | "
                         f"{v['pdms_lost']:.2f} |")
            first = False
            for label, sub in sorted(v.get("by_detail", {}).items(),
                                     key=lambda kv: -kv[1]["pdms_lost"]):
                lines.append(f"| | | | - {label} | {sub['samples']} | | {sub['pdms_lost']:.2f} |")
    return "\n".join(lines) + "\n"


def worst_table(rep: dict, count: int = 10) -> str:
    """Markdown: the worst samples of one report, one line each, with the spot to look at."""
    lines = [f"worst samples of {rep['planner']}:",
             "| scene | split | index | PDMS | main cause | position | lane | what is near |",
             "|---|---|---:|---:|---|---|---|---|"]
    for r in rep["worst"][:count]:
        lines.append(f"| {r['scene_id']} | {r.get('split', '')} | {r.get('sample_index', '')} "
                     f"| {r['pdms']:.3f} | {r['main_cause']} | {r['position'][:2]} | "
                     f"{r['lane_id']} | {near_text(r)} |")
    return "\n".join(lines) + "\n"


def near_text(r: dict) -> str:
    """One phrase for the main cause's detail of a worst-sample row."""
    c = r["main_cause"]
    d = r.get("nc" if c == "nc_static" else c, {})
    if c in ("nc", "nc_static", "ttc") and "object_id" in d:
        standing = ", standing" if d["object_standing"] else ""
        return (f"object {d['object_id']} at {d['centre_distance_m']} m (box "
                f"{d['box_distance_m']} m, t {d['t_s']} s{standing})")
    if c == "dac" and "gap_m" in d:
        return (f"corner {d['gap_m']} m off at t {d['t_s']} s, lane {d['lane_id']} kink "
                f"{d['lane_kink_deg']} deg")
    if c == "ep":
        bits = [f"v {d.get('ego_speed_mps')} m/s, progress {d.get('progress_m')} of "
                f"{d.get('reference_progress_m')} m"]
        if "light_ahead" in d:
            bits.append(f"light {d['light_ahead']['state']} {d['light_ahead']['distance_m']} m")
        if "vehicle_ahead" in d:
            bits.append(f"vehicle {d['vehicle_ahead']['object_id']} "
                        f"{d['vehicle_ahead']['distance_m']} m at "
                        f"{d['vehicle_ahead']['speed_mps']} m/s")
        return ", ".join(bits)
    if c == "comfort":
        return ", ".join(f"{k} {v['value']}" for k, v in d.items())
    return str(d.get("note", ""))
