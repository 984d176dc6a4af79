"""An exported TorchScript model file (the shared model interface) as a Planner.

Inputs come from the feature builder (``sng.features.FeatureBuilder``, the C++ code training and
the runtime use) configured from the file's metadata.json and token_table.json: TBT text,
navigation path and command from the SNG core (no noise), TBT ids, ego = (vx, vy, ax, ay), the
front image (``Observation.images``: the closed-loop world's rendered RGB frame or the
sample's JPEG) through the file's image_preprocessing block, and for a model with the input
``lights`` the traffic-light channels from the scene's lights (``scene.traffic_lights``: what
the world's perception would report, as the node receives them on TRAFFIC_LIGHTS). The model's
plans are smoothed as the node smooths them (``sng.features.smooth_plan``, the node's
``smooth_model_plan``; ``smooth=False``: the raw output).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch

from sng import core
from sng.eval.planners import Observation
from sng.features import FeatureBuilder, smooth_plan
from sng.models.planner import INPUT_NAMES
from sng.models.tokenizer import TableEncoder
from sng.sample import light_observations


class TorchScriptPlanner:
    needs_image = True
    privileged = False

    def __init__(self, path: str | Path, smooth: bool = True) -> None:
        path = Path(path)
        # the node's smooth_model_plan: plans smoothed as the node smooths them before its checks
        self.smooth = bool(smooth)
        if not path.is_file():
            raise ValueError(f"model: {path} does not exist")
        extra = {"metadata.json": "", "token_table.json": ""}
        self.module = torch.jit.load(str(path), map_location="cpu", _extra_files=extra)
        self.module.eval()
        for key, value in extra.items():
            if not value:
                raise ValueError(f"model {path}: extra file {key} is missing")
        self.metadata = json.loads(extra["metadata.json"])
        self.token_table = json.loads(extra["token_table.json"])
        self.builder = FeatureBuilder.from_metadata(self.metadata, self.token_table)
        self.encoder = TableEncoder(self.token_table)   # the builder's C++ encoder, for edits
        kind = "model" if self.smooth else "model_raw"
        self.name = f"{kind}:{self.metadata.get('name', path.stem)}"
        # the forward inputs in order (INPUT_NAMES, then any extra camera's image_<camera>,
        # then "lights" for a model reading the traffic-light input)
        spec = self.metadata.get("input_spec", {}).get("inputs")
        self.input_names = tuple(i["name"] for i in spec) if spec else INPUT_NAMES
        if self.input_names[:len(INPUT_NAMES)] != INPUT_NAMES:
            raise ValueError(f"model {path}: input_spec {list(self.input_names)} does not start "
                             f"with {list(INPUT_NAMES)}")
        extra_inputs = self.input_names[len(INPUT_NAMES):]
        unknown = [n for n in extra_inputs if n != "lights" and not n.startswith("image_")]
        if unknown:
            raise ValueError(f"model {path}: inputs {unknown} are not known (known after "
                             f"{INPUT_NAMES[-1]}: image_<camera>, lights)")
        self.reads_lights = "lights" in extra_inputs
        # the cameras it reads ("front", then each extra image_<camera> input): a closed loop
        # renders them for it
        self.cameras = ("front", *(n.removeprefix("image_") for n in extra_inputs
                                   if n.startswith("image_")))
        self._torch = torch

    def inputs(self, observation: Observation, counterfactual: str = "none",
               with_image: bool = True) -> dict:
        """The feature builder's output for an observation (numpy arrays, batch of one), with the
        navigation replaced by its counterfactual when one is named
        (``sng.features.COUNTERFACTUALS``: mirror, mirror_path, mirror_text, swap_command);
        without the ``image`` key when ``with_image`` is false."""
        scene = observation.scene
        if not with_image:
            image = None
        elif "front" in observation.images:
            image = self._image_array(observation.images["front"])
        else:
            raise ValueError(f"{self.name}: the observation has no front image")
        route = core.Route(np.asarray(scene.route_xy, np.float64),
                           np.asarray(scene.maneuvers, np.float64))
        f = self.builder.build(route, np.asarray(scene.ego_pose, np.float64),
                               np.asarray(scene.ego_state, np.float64),
                               s_hint=scene.route_s, image=image,
                               counterfactual=counterfactual,
                               lights=(light_observations(scene.traffic_lights)
                                       if self.reads_lights else None))
        if with_image:
            for camera in self.cameras[1:]:                   # the model's other cameras
                name = f"image_{camera}"
                src = observation.images.get(camera)
                if src is None:
                    raise ValueError(f"{self.name}: the observation has no {camera} image (the "
                                     "model reads that camera)")
                f[name] = self.builder.image(src)
        return f

    @staticmethod
    def _image_array(image: np.ndarray | bytes) -> np.ndarray | bytes:
        """A rendered frame as a uint8 array; JPEG bytes unchanged (the builder decodes them)."""
        return image if isinstance(image, bytes) else np.asarray(image, dtype=np.uint8)

    def forward_inputs(self, inputs: list[dict]) -> np.ndarray:
        """(n, 8, 3) plans for n input dicts (as ``inputs`` returns them), one batched pass."""
        torch = self._torch
        batch = {k: torch.from_numpy(np.stack([np.asarray(f[k]) for f in inputs]))
                 for k in self.input_names if k != "command"}
        batch["command"] = torch.tensor([int(f["command"]) for f in inputs], dtype=torch.int64)
        with torch.no_grad():
            traj = self.module(*(batch[k] for k in self.input_names))
        plans = traj.double().numpy()
        if plans.shape != (len(inputs), 8, 3):
            raise ValueError(f"{self.name}: output shape {tuple(traj.shape)}, expected "
                             f"({len(inputs)}, 8, 3)")
        if self.smooth:    # from the ego channels' (vx, vy), as the node does
            plans = np.stack([smooth_plan(p, np.asarray(f["ego"], np.float64))[0] if
                              np.isfinite(p).all() else p for p, f in zip(plans, inputs)])
        return plans

    def plan(self, observation: Observation, counterfactual: str = "none") -> np.ndarray:
        """The model's (8, 3) plan; with a counterfactual, the plan for that navigation."""
        return self.forward_inputs([self.inputs(observation, counterfactual)])[0]
