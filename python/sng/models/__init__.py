"""Learned planners: SNG-VLA and the baselines, one stack (see README.md in this folder)."""

from __future__ import annotations

from sng.models.baselines import EgoMlp, Transfuser
from sng.models.config import ModelConfig, preset
from sng.models.planner import (
    INPUT_NAMES,
    Planner,
    camera_input,
    check_inputs,
    input_names,
    input_spec,
)
from sng.models.sng_vla import SngVla

__all__ = [
    "INPUT_NAMES",
    "EgoMlp",
    "ModelConfig",
    "Planner",
    "SngVla",
    "Transfuser",
    "build_model",
    "camera_input",
    "check_inputs",
    "input_names",
    "input_spec",
    "preset",
]


def build_model(cfg: ModelConfig) -> Planner:
    """The planner ``cfg.arch`` names, with random weights."""
    cfg.validate()
    return {"sng_vla": SngVla, "transfuser": Transfuser, "ego_mlp": EgoMlp}[cfg.arch](cfg)
