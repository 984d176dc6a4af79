"""Hand-made driving samples for the SNG-QA tests (no simulator): a route east along y = 0 that
turns at x = 100 m (or goes on), lanes e_0 (y = 0, rightmost) and e_1 (y = 3.2), vehicles and
traffic lights where a test puts them, and an expert future of a chosen motion."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from sng.sample import Sample

LEFT, RIGHT, STRAIGHT, ROUNDABOUT = 3, 4, 2, 8
HINT_NONE, HINT_EXIT = 1, 7


def future_of(speed_mps: float, accel_mps2: float = 0.0, yaw_rate: float = 0.0,
              lateral_m: float = 0.0) -> np.ndarray:
    """(8, 3) ego-frame poses at 0.5..4 s: constant acceleration (never reversing), constant
    yaw rate, a lateral shift growing linearly to ``lateral_m``."""
    out, x, y, yaw, v = [], 0.0, 0.0, 0.0, speed_mps
    for k in range(1, 9):
        for _ in range(10):
            v = max(0.0, v + accel_mps2 * 0.05)
            x += v * 0.05 * math.cos(yaw)
            y += v * 0.05 * math.sin(yaw)
            yaw += yaw_rate * 0.05
        out.append([x, y + lateral_m * k / 8, yaw])
    return np.array(out)


def make_sample(ego_x: float = 40.0, speed_mps: float = 8.0, future: np.ndarray | None = None,
                action: int = LEFT, hint: int = HINT_NONE, exit_number: int = 0,
                maneuver_s: float = 100.0, vehicles: list[tuple] = (),
                lights: list[tuple] = (), tags: tuple = (), two_lanes: bool = True,
                scene_id: str = "s", t: float = 0.0) -> Sample:
    """``vehicles``: (x, y, yaw, speed) world frame; ``lights``: (x, y, state 0 red 1 yellow 2
    green) world frame."""
    turn = {LEFT: 1.0, RIGHT: -1.0}.get(action, 0.0)
    route = (np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 100.0 * turn]]) if turn else
             np.array([[0.0, 0.0], [100.0, 0.0], [250.0, 0.0]]))
    maneuvers = np.array([[maneuver_s, action, hint, exit_number]], dtype=float)
    objs = np.zeros((len(vehicles), 10))
    for i, (x, y, yaw, v) in enumerate(vehicles):
        objs[i] = [x, y, yaw, 4.6, 1.8, 1.5, v * math.cos(yaw), v * math.sin(yaw), 1, 100 + i]
    lanes = [np.array([[-50.0, 0.0], [100.0, 0.0]])]
    ids = ["e_0"]
    if two_lanes:
        lanes.append(np.array([[-50.0, 3.2], [100.0, 3.2]]))
        ids.append("e_1")
    return Sample(
        scene_id=scene_id, map_name="m", t=t, image_front=b"\xff\xd8fake", camera_front=np.eye(3),
        camera_front_extrinsics=np.eye(4), ego_pose=np.array([ego_x, 0.0, 0.0]),
        ego_state=np.array([speed_mps, 0.0, 0.0, 0.0]), ego_history=np.zeros((5, 7)),
        yaw_rate=0.0, route_xy=route, maneuvers=maneuvers, command=1,
        future=future_of(speed_mps) if future is None else future, objects=objs,
        objects_future=np.full((len(vehicles), 8, 3), np.nan), drivable_area=[], lanes=lanes,
        lane_ids=ids, traffic_lights=np.array(lights, dtype=float).reshape(-1, 3),
        route_s=ego_x, tags=list(tags))


#: name -> sample keyword arguments
SCENES = {
    "free_road_left_turn_ahead": dict(ego_x=40.0, speed_mps=8.0),
    "turning_left_now": dict(ego_x=96.0, speed_mps=5.0,
                             future=future_of(5.0, yaw_rate=0.35)),
    "red_light_stop": dict(ego_x=60.0, speed_mps=6.0, future=future_of(6.0, accel_mps2=-2.0),
                           lights=[(80.0, 0.0, 0)], tags=("traffic_light",)),
    "waiting_at_red_behind_lead": dict(
        ego_x=70.0, speed_mps=0.0, future=future_of(0.0), lights=[(85.0, 0.0, 0)],
        vehicles=[(78.0, 0.0, 0.0, 0.0)], tags=("traffic_light",)),
    "start_on_green": dict(ego_x=70.0, speed_mps=0.0, future=future_of(0.0, accel_mps2=1.5),
                           lights=[(85.0, 0.0, 2)], tags=("traffic_light",)),
    "slow_for_lead": dict(ego_x=30.0, speed_mps=10.0, future=future_of(10.0, accel_mps2=-1.5),
                          vehicles=[(50.0, 0.0, 0.0, 4.0), (20.0, 3.2, 0.0, 9.0)]),
    "roundabout_second_exit": dict(ego_x=40.0, speed_mps=7.0, action=ROUNDABOUT,
                                   hint=HINT_EXIT, exit_number=2, maneuver_s=90.0,
                                   tags=("roundabout",)),
    "lane_change_left": dict(ego_x=20.0, speed_mps=8.0,
                             future=future_of(8.0, lateral_m=3.2)),
    "right_turn_ahead_single_lane": dict(ego_x=50.0, speed_mps=8.0, action=RIGHT,
                                         two_lanes=False),
    "straight_on": dict(ego_x=50.0, speed_mps=12.0, action=STRAIGHT,
                        vehicles=[(40.0, -3.2, np.pi, 12.0)]),
}


_WORLD: dict[str, object] = {}


def tiny_world(tmp_path_factory) -> Path:
    """A small SUMO world dataset (a grid and a roundabout map, 2 scenes each, 30 s: ~200
    samples in ~7 s), built once per test session."""
    from sng.world.generate import GenerateConfig, generate
    if "path" not in _WORLD:
        out = Path(tmp_path_factory.mktemp("qa_world")) / "world"
        generate(out, GenerateConfig(scenes=4, seed=3, scenes_per_map=2, max_duration_s=30.0,
                                     vehicles=40, kinds=("grid", "roundabout"), workers=1),
                 progress=False)
        _WORLD["path"] = out
    return _WORLD["path"]


def write_dataset(root: Path, shards: dict[str, list[Sample]]) -> Path:
    """A dataset folder in the world's format: ``{"train/shard-00000.sng": [samples]}``."""
    import hashlib
    import json

    from sng.world.shards import ShardWriter
    entries = []
    for path, samples in shards.items():
        (root / path).parent.mkdir(parents=True, exist_ok=True)
        with ShardWriter(root / path) as w:
            for s in samples:
                w.add(s)
        entries.append({"path": path, "split": path.split("/")[0], "samples": len(samples),
                        "sha256": hashlib.sha256((root / path).read_bytes()).hexdigest()})
    (root / "manifest.json").write_text(json.dumps({"format_version": 1, "shards": entries,
                                                    "samples": sum(len(v) for v in
                                                                   shards.values())}))
    return root
