"""An exported TorchScript model file (the shared model interface) as a Planner.

Inputs come from the feature builder (``sng.features.FeatureBuilder``, the C++ code training and
the runtime use) configured from the file's metadata.json and token_table.json: TBT text,
navigation path and command from the SNG core (no noise), TBT ids, ego = (vx, vy, ax, ay), the
front image (the closed-loop world's rendered RGB frame, else the sample's JPEG) through the
file's image_preprocessing block.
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

        from sng.features import FeatureBuilder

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
        self.builder = FeatureBuilder.from_metadata(self.metadata,
                                                    json.loads(extra["token_table.json"]))
        self.name = f"model:{self.metadata.get('name', path.stem)}"
        self._torch = torch

    def inputs(self, observation: Observation, counterfactual: str = "none") -> dict:
        """The feature builder's output for an observation (numpy arrays, batch of one), with the
        navigation replaced by its counterfactual when one is named
        (``sng.features.COUNTERFACTUALS``: mirror, mirror_path, mirror_text, swap_command)."""
        from sng import core

        scene = observation.scene
        raw = getattr(observation.raw, "image_front", None)
        if raw is not None:
            image = np.asarray(raw, dtype=np.uint8)
        elif observation.sample is not None:
            image = observation.sample.image_front
        else:
            raise ValueError(f"{self.name}: the observation has no front image")
        route = core.Route(np.asarray(scene.route_xy, np.float64),
                           np.asarray(scene.maneuvers, np.float64))
        return self.builder.build(route, np.asarray(scene.ego_pose, np.float64),
                                  np.asarray(scene.ego_state, np.float64),
                                  s_hint=scene.route_s, image=image,
                                  counterfactual=counterfactual)

    def plan(self, observation: Observation, counterfactual: str = "none") -> np.ndarray:
        """The model's (8, 3) plan; with a counterfactual, the plan for that navigation."""
        from sng.models import INPUT_NAMES

        torch = self._torch
        f = self.inputs(observation, counterfactual)
        args = {k: torch.from_numpy(np.asarray(f[k]))[None] for k in INPUT_NAMES
                if k != "command"}
        args["command"] = torch.tensor([int(f["command"])], dtype=torch.int64)
        with torch.no_grad():
            traj = self.module(*(args[k] for k in INPUT_NAMES))
        plan = traj[0].double().numpy()
        if plan.shape != (8, 3):
            raise ValueError(f"{self.name}: output shape {tuple(traj.shape)}, expected (1, 8, 3)")
        return plan
