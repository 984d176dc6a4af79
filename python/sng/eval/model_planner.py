"""An exported TorchScript model file (the shared model interface) as a Planner.

Inputs are built exactly as the model engineer's contract says (python/sng/models/README.md):
TBT text, navigation path and command from the SNG core (`sng.core.ComputeSngBatch`, no noise),
TBT ids from the file's token_table.json (`sng.models.tokenizer.TableEncoder`), the front image
through `sng.models.preprocess.preprocess_image` with the file's image_preprocessing block, ego =
(vx, vy, ax, ay).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from sng.eval.planners import Observation


class TorchScriptPlanner:
    needs_image = True
    privileged = False

    def __init__(self, path: str | Path) -> None:
        import torch

        from sng.models.tokenizer import TableEncoder

        path = Path(path)
        if not path.is_file():
            raise ValueError(f"model: {path} does not exist")
        extra = {"metadata.json": "", "token_table.json": ""}
        self.module = torch.jit.load(str(path), map_location="cpu", _extra_files=extra)
        self.module.eval()
        for key, value in extra.items():
            if not value:
                raise ValueError(f"model {path}: extra file {key} is missing")
        self.metadata = json.loads(extra["metadata.json"])
        self.encoder = TableEncoder(json.loads(extra["token_table.json"]))
        self.name = f"model:{self.metadata.get('name', path.stem)}"
        self._torch = torch

    def _image(self, observation: Observation) -> np.ndarray:
        from sng.models.preprocess import decode_jpeg_rgb, preprocess_image

        spec = self.metadata["image_preprocessing"]
        raw = getattr(observation.raw, "image_front", None)
        if raw is not None:
            rgb = np.asarray(raw, dtype=np.uint8)
        elif observation.sample is not None:
            rgb = decode_jpeg_rgb(observation.sample.image_front, spec)
        else:
            raise ValueError(f"{self.name}: the observation has no front image")
        return preprocess_image(rgb, spec)

    def plan(self, observation: Observation) -> np.ndarray:
        from sng import core

        torch = self._torch
        scene = observation.scene
        route = core.Route(np.asarray(scene.route_xy, np.float64),
                           np.asarray(scene.maneuvers, np.float64))
        path_meta = self.metadata["path"]
        params = core.SngParams(num_points=int(path_meta["num_points"]),
                                spacing_m=float(path_meta["spacing_m"]))
        hints = None if scene.route_s is None else np.array([scene.route_s])
        out = core.ComputeSngBatch(route, scene.ego_pose[None], np.array([scene.speed_mps]),
                                   params, s_hints=hints)
        ids, mask = self.encoder.encode(out["text"][0])
        with torch.no_grad():
            traj = self.module(
                torch.tensor([ids], dtype=torch.int64), torch.tensor([mask], dtype=torch.bool),
                torch.tensor(out["path"][:1], dtype=torch.float32),
                torch.tensor(out["mask"][:1], dtype=torch.float32),
                torch.tensor([int(out["command"][0])], dtype=torch.int64),
                torch.from_numpy(self._image(observation))[None],
                torch.tensor(scene.ego_state[None], dtype=torch.float32))
        plan = traj[0].double().numpy()
        if plan.shape != (8, 3):
            raise ValueError(f"{self.name}: output shape {tuple(traj.shape)}, expected (1, 8, 3)")
        return plan
