"""On-policy training data (DAgger: Ross, Gordon and Bagnell 2011, "A Reduction of Imitation
Learning and Structured Prediction to No-Regret Online Learning").

A planner drives closed-loop routes (``sng.eval.closed_loop.run_route``, the planner's plans
move the ego); at every 2 Hz replan the world's expert labels the state the planner reached with
its own 4 s plan from there (``sng.world.closed_loop.ExpertPlanner.label``: the expert's speed
policy from the ego's speed and acceleration, and its way back to the lane's line when the ego
is off it). The states are the planner's, so the data holds the situations its own mistakes lead
to (creeping up to a red stop line, drifting off the centerline) that the expert's driving never
shows; trained on together with the expert's data (``data.extra_roots``), the planner learns
what to do there.

Output: a dataset folder as ``sng-world generate`` writes it (``manifest.json``,
``train/shard-NNNNN.sng`` one per route, ``maps/``), every sample in split train and tagged
``on_policy`` (and ``recovery`` with ``recovery_offset`` where the label is a way back). A
sample is a replan with 2 s of the planner's history (its own replans, 0.5 s apart) and 4 s of
recorded objects after it; states off the lane with no comfortable way back are not labelled
(counted in the route's record). Routes already written (``routes/NNNNN.json``) are kept: a run
that was stopped resumes.

    sng-eval onpolicy --planner node_noguard:M.pt --map TRAIN_MAPS_DIR --routes 4 --out DIR
"""

from __future__ import annotations

import hashlib
import json
import math
import shutil
import sys
import time
from collections import Counter
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from sng.eval.closed_loop import RouteSpec, route_map_path, run_route
from sng.eval.planners import Planner
from sng.geometry import world_to_ego
from sng.sample import FUTURE_POSES, HISTORY_FRAMES, Sample
from sng.world import maps
from sng.world import sampling as smp
from sng.world.closed_loop import ClosedLoopWorld, ExpertLabel, WorldState
from sng.world.dataset import SPLITS
from sng.world.generate import build_manifest, lateral_bin
from sng.world.scene import (
    LOCAL_RADIUS_M,
    Frame,
    encode_jpeg,
    object_futures,
    route_command,
    route_speed_limit_mps,
    sample_tags,
)
from sng.world.shards import ShardWriter

TAG = "on_policy"


@dataclass
class _Replan:
    """What a sample needs of one replan (images encoded: a route's states would not fit)."""
    state: WorldState
    label: ExpertLabel
    front_jpeg: bytes
    narrow_jpeg: bytes | None
    command: int
    speed_limit_mps: float


class RouteRecorder:
    """``run_route``'s ``on_replan``: labels every replan with the world's expert and keeps
    what the route's samples need; ``samples()`` builds them once the route is driven."""

    def __init__(self) -> None:
        self.world: ClosedLoopWorld | None = None
        self.expert = None
        self.replans: list[_Replan] = []
        self.unlabelled = 0   # replans off the lane with no comfortable way back

    def __call__(self, world: ClosedLoopWorld, state: WorldState, plan: np.ndarray) -> None:
        if self.world is None:
            self.world, self.expert = world, world.expert_planner()
        if state.image_front is None:
            raise ValueError("onpolicy: the world rendered no front camera (run_route render)")
        label = self.expert.label(state, recover=True)
        narrow = state.image_front_narrow
        self.replans.append(_Replan(
            # the images are kept encoded; the state without them
            state=_without_images(state), label=label,
            front_jpeg=encode_jpeg(state.image_front),
            narrow_jpeg=encode_jpeg(narrow) if narrow is not None else None,
            command=route_command(world.plan, np.asarray(state.ego_pose, float), state.route_s),
            speed_limit_mps=route_speed_limit_mps(world.plan, state.route_s)))

    def samples(self, scene_id: str, map_name: str, map_id: str) -> list[Sample]:
        """A sample per replan with HISTORY_FRAMES - 1 replans before it and FUTURE_POSES
        after it (history and object futures are the recorded ones), labelled."""
        if self.world is None:
            return []
        world, rs = self.world, self.replans
        spans = smp.maneuver_spans(world.plan, world.rn)
        out = []
        for k in range(HISTORY_FRAMES - 1, len(rs) - FUTURE_POSES):
            r = rs[k]
            if not r.label.recovered:
                self.unlabelled += 1
                continue
            out.append(self._sample(k, spans, scene_id, map_name, map_id))
        return out

    def _sample(self, k: int, spans: list, scene_id: str, map_name: str,
                map_id: str) -> Sample:
        world, rs = self.world, self.replans
        r, st = rs[k], rs[k].state
        pose = np.asarray(st.ego_pose, float)
        hist_rows = [rs[k - (HISTORY_FRAMES - 1 - j)].state for j in range(HISTORY_FRAMES)]
        hist = np.concatenate([
            world_to_ego(np.array([h.ego_pose for h in hist_rows], float), pose),
            np.array([[h.ego_state[c] for c in ("vx", "vy", "ax", "ay")] for h in hist_rows])],
            1)
        objs = np.asarray(st.objects, float).reshape(-1, 10)
        obj_future = object_futures(objs, [rs[k + 1 + j].state.objects
                                           for j in range(FUTURE_POSES)])
        states = r.label.states
        first = states[0]
        frame = Frame(st.t, k, objs, st.traffic_lights, first.yielding, first.stopped_for_light,
                      st.route_lights, first.ring_busy, first.lead_gap_m, first.lead_speed)
        v = float(st.ego_state["vx"])
        tags = sample_tags(world.plan, world.rn, st.route_s, frame,
                           np.array([s.a for s in states]), any(s.emergency for s in states),
                           objs, pose, v)
        recovery = r.label.recovery_offset
        if recovery is not None:
            tags.append("recovery")
        tags.append(TAG)
        tag, nxt, _ = smp.next_maneuver(spans, st.route_s, float(states[-1].s))
        spec = world.spec
        narrow = spec.narrow_camera if r.narrow_jpeg is not None else None
        return Sample(
            scene_id=scene_id, map_name=map_name, t=float(st.t), image_front=r.front_jpeg,
            camera_front=spec.camera.K, camera_front_extrinsics=spec.camera.extrinsics,
            ego_pose=pose,
            ego_state=np.array([st.ego_state[c] for c in ("vx", "vy", "ax", "ay")]),
            ego_history=hist, yaw_rate=float(st.ego_state["yaw_rate"]),
            route_xy=st.route_xy, maneuvers=st.maneuvers, command=r.command,
            future=r.label.plan, objects=objs, objects_future=obj_future,
            drivable_area=world.rn.local_drivable(pose[0], pose[1], LOCAL_RADIUS_M),
            lanes=list(st.lanes), lane_ids=list(st.lane_ids),
            traffic_lights=np.asarray(st.traffic_lights, float).reshape(-1, 3),
            route_s=float(st.route_s), tags=[t for t in dict.fromkeys(tags)],
            image_front_narrow=r.narrow_jpeg,
            camera_front_narrow=narrow.K if narrow is not None else None,
            camera_front_narrow_extrinsics=narrow.extrinsics if narrow is not None else None,
            maneuver_tag=tag, next_maneuver=None if nxt is None else nxt.row,
            next_maneuver_distance_m=math.nan if nxt is None else nxt.start_s - st.route_s,
            recovery_offset=recovery, map_id=map_id, speed_limit_mps=r.speed_limit_mps)


def _without_images(state: WorldState) -> WorldState:
    return replace(state, image_front=None, image_front_narrow=None)


def collect(specs: list[RouteSpec], planner: Planner, out: str | Path,
            progress: bool = True) -> dict:
    """Drive ``specs`` with ``planner``, write the labelled samples as a dataset under ``out``
    (split train; maps in ``out/maps``) and return its manifest. Routes whose record
    ``routes/NNNNN.json`` exists are not driven again."""
    out_dir = Path(out)
    for d in ("maps", "routes", *SPLITS):
        (out_dir / d).mkdir(parents=True, exist_ok=True)
    (out_dir / "manifest.json").unlink(missing_ok=True)
    results = []
    t0 = time.monotonic()
    for i, spec in enumerate(specs):
        rec_path = out_dir / "routes" / f"{i:05d}.json"
        if rec_path.is_file():
            results.append(json.loads(rec_path.read_text()))
            continue
        results.append(_collect_route(i, spec, planner, out_dir))
        rec_path.write_text(json.dumps(results[-1], indent=1, sort_keys=True))
        if progress:
            r = results[-1]
            print(f"[onpolicy] {i + 1}/{len(specs)} {spec.name}: {r['samples']} samples "
                  f"({r['unlabelled']} unlabelled), DS {100 * r['driving_score']:.1f}, "
                  f"{time.monotonic() - t0:.0f} s", file=sys.stderr, flush=True)
    config = {"recipe": "onpolicy", "planner": planner.name,
              "routes": [asdict(s) for s in specs]}
    text = json.dumps(build_manifest(config, results), indent=1, sort_keys=True)
    tmp = out_dir / "manifest.json.partial"
    tmp.write_text(text)
    tmp.replace(out_dir / "manifest.json")
    return json.loads(text)


def _collect_route(i: int, spec: RouteSpec, planner: Planner, out_dir: Path) -> dict:
    maps_dir = out_dir / "maps"
    net = route_map_path(spec, maps_dir)
    if net.parent.resolve() != maps_dir.resolve():
        # a generated map is built in a sub-folder: the dataset's maps/ holds a copy (the
        # samples name it by its content-hash id, sng.world.dataset.map_file)
        target = maps_dir / net.name
        if not target.is_file():
            shutil.copyfile(net, target)
        net = target
    recorder = RouteRecorder()
    result = run_route(spec, planner, maps_dir, score_plans=False, on_replan=recorder,
                       render=True)
    name = spec.map_name
    samples = recorder.samples(f"onpolicy-{spec.name}-{spec.seed}", name, maps.map_id(net))
    rel = f"train/shard-{i:05d}.sng"
    tags, mtags, lateral = Counter(), Counter(), Counter()
    with ShardWriter(out_dir / rel) as writer:
        for s in samples:
            writer.add(s)
            tags.update(s.tags)
            mtags[s.maneuver_tag] += 1
            if s.recovery_offset is None:
                lateral[lateral_bin(float(s.future[-1, 1]))] += 1
    digest = hashlib.sha256((out_dir / rel).read_bytes()).hexdigest()
    return {"path": rel, "split": "train", "map": name, "map_path": f"maps/{net.name}",
            "kind": spec.map_kind, "map_seed": spec.map_seed, "scenes": 1,
            "samples": len(samples), "sha256": digest, "failures": [],
            "tags": dict(tags), "maneuver_tags": dict(mtags),
            "lateral": {str(k): v for k, v in lateral.items()}, "branches": {},
            "unlabelled": recorder.unlabelled, "replans": len(recorder.replans),
            "route": spec.name, "driving_score": result.driving_score,
            "completion": result.completion, "infractions": result.infractions}
