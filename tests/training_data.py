"""A tiny world dataset in the world's shard format, for the training tests (no simulator)."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np

from sng.sample import Sample

# (scene, tags, maneuver action at s = 100 m: 3 turn left, 4 turn right, 2 straight)
TRAIN_SCENES = (("left", ("turn",), 3), ("right", ("turn", "traffic_light"), 4),
                ("straight", ("straight",), 2))
VAL_SCENES = (("val_left", ("turn",), 3), ("val_straight", ("straight",), 2))


def make_sample(scene: str, ego_x: float, tags: tuple, action: int, seed: int) -> Sample:
    """A route east along y = 0 for 100 m, then north (action 3) or south (4) or on east (2);
    the expert drives at 10 m/s along it; the image is random JPEG noise; a "traffic_light"
    scene has a red light whose stop line lies at x = 98 m."""
    turn = {3: 1.0, 4: -1.0}.get(action, 0.0)
    route = (np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 100.0 * turn]]) if turn else
             np.array([[0.0, 0.0], [100.0, 0.0], [200.0, 0.0]]))
    rng = np.random.default_rng(seed)
    img = rng.integers(0, 256, (256, 512, 3), dtype=np.uint8)
    ok, jpeg = cv2.imencode(".jpg", cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
    assert ok
    s = ego_x + 5.0 * np.arange(1, 9)
    future = np.stack([np.minimum(s, 100.0) - ego_x, np.maximum(s - 100.0, 0.0) * turn,
                       np.where(s > 100.0, turn * np.pi / 2, 0.0)], -1)
    return Sample(scene_id=scene, map_name=f"map_{scene}", t=ego_x / 10.0,
                  image_front=jpeg.tobytes(), camera_front=np.eye(3),
                  camera_front_extrinsics=np.eye(4), ego_pose=np.array([ego_x, 0.0, 0.0]),
                  ego_state=np.array([10.0, 0.0, 0.1, 0.0]), ego_history=np.zeros((5, 7)),
                  yaw_rate=0.0, route_xy=route, maneuvers=np.array([[100.0, action, 1, 0]]),
                  command=1, future=future, objects=np.zeros((0, 10)),
                  objects_future=np.zeros((0, 8, 3)), drivable_area=[], lanes=[], lane_ids=[],
                  traffic_lights=(np.array([[98.0, 0.5, 0.0]]) if "traffic_light" in tags
                                  else np.zeros((0, 3))),   # red, 0.5 m beside the route
                  route_s=ego_x, tags=list(tags))


def write_dataset(root: Path, per_scene: int = 6) -> Path:
    """train: 3 scenes x per_scene samples (2 shards), val: 2 scenes, test: 1; manifest.json."""
    from sng.world.shards import ShardWriter
    shards = []
    seed = 0
    for split, scenes in (("train", TRAIN_SCENES), ("val", VAL_SCENES), ("test", VAL_SCENES[:1])):
        (root / split).mkdir(parents=True)
        groups = [scenes[:2], scenes[2:]] if split == "train" else [scenes]
        for k, group in enumerate(groups):
            path = f"{split}/shard-{k:05d}.sng"
            n = 0
            with ShardWriter(root / path) as w:
                for name, tags, action in group:
                    for x in np.linspace(20.0, 95.0, per_scene):
                        w.add(make_sample(name, float(x), tags, action, seed))
                        seed += 1
                        n += 1
            shards.append({"path": path, "split": split, "samples": n})
    (root / "manifest.json").write_text(json.dumps({"format_version": 1, "shards": shards}))
    return root
