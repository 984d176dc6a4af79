"""Counterfactual navigation: the same scene with the navigation inputs edited, for measuring
whether a planner follows its navigation (sng.eval.responsiveness).

An edit acts on the model-side navigation features (the SNG core's output), never on the scene:
- counterfactual "mirror_path": the navigation path mirrored about the ego's x axis (y -> -y);
  "mirror_text": "left" <-> "right" swapped in the TBT text (maneuver phrases and hints such as
  "enter the left turn lane"; roundabout exit numbers are kept); "swap_command": the NAVSIM
  command left <-> right (forward and unknown unchanged); "mirror": all three;
- drop "path": path and path mask all zero (no path point is valid); drop "text": the TBT text
  empty (the encoder's bos, eos only).

A planner that takes edits implements `NavigationPlanner.plan(observation, edit)`.
`navigation_planner(planner)` adapts the eval's planners: planners that read no navigation
(constant velocity, expert replay, or `reads_navigation = False`) give their factual plan for every
edit; a TorchScript model file gets the feature builder's counterfactual inputs
(`_EditedModelInputs`: `sng.features`, the C++ code training and the runtime use; `mirror_text`
below is the same swap on a text, kept for planners that edit text themselves); any other
planner has no counterfactual (None), and its responsiveness is not reported.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from sng.enums import Command
from sng.eval.model_planner import TorchScriptPlanner
from sng.eval.planners import ConstantVelocity, ExpertReplay, Observation
from sng.features import drop_navigation

COUNTERFACTUALS = ("none", "mirror", "mirror_path", "mirror_text", "swap_command")
DROPS = ("none", "path", "text")


_SIDE = re.compile(r"\b(left|right)\b", re.IGNORECASE)


@dataclass(frozen=True)
class NavigationEdit:
    counterfactual: str = "none"   # one of COUNTERFACTUALS
    drop: str = "none"             # one of DROPS: input removed (in factual and counterfactual)

    def __post_init__(self) -> None:
        if self.counterfactual not in COUNTERFACTUALS:
            raise ValueError(f"NavigationEdit.counterfactual: unknown {self.counterfactual!r}; "
                             f"known: {COUNTERFACTUALS}")
        if self.drop not in DROPS:
            raise ValueError(f"NavigationEdit.drop: unknown {self.drop!r}; known: {DROPS}")

    @property
    def mirrors_path(self) -> bool:
        return self.counterfactual in ("mirror", "mirror_path")

    @property
    def mirrors_text(self) -> bool:
        return self.counterfactual in ("mirror", "mirror_text")

    @property
    def swaps_command(self) -> bool:
        return self.counterfactual in ("mirror", "swap_command")

    @property
    def is_factual(self) -> bool:
        return self.counterfactual == "none" and self.drop == "none"


FACTUAL = NavigationEdit()


def mirror_text(text: str) -> str:
    """TBT text with the words left and right swapped (case kept)."""

    def swap(m: re.Match) -> str:
        word = m.group(0)
        other = "right" if word.lower() == "left" else "left"
        return other.capitalize() if word[0].isupper() else other

    return _SIDE.sub(swap, text)


def swap_command(command: int) -> int:
    """NAVSIM command with left and right exchanged."""
    return {Command.LEFT: Command.RIGHT, Command.RIGHT: Command.LEFT}.get(int(command),
                                                                         int(command))


def edit_text(text: str, edit: NavigationEdit) -> str:
    if edit.drop == "text":
        return ""
    return mirror_text(text) if edit.mirrors_text else text


def edit_path(path: np.ndarray, mask: np.ndarray,
              edit: NavigationEdit) -> tuple[np.ndarray, np.ndarray]:
    """Path (..., N, 2) ego frame and mask (..., N) after the edit (copies)."""
    path = np.array(path, dtype=float, copy=True)
    mask = np.array(mask, dtype=float, copy=True)
    if path.shape[-1] != 2 or path.shape[:-1] != mask.shape:
        raise ValueError(f"path {path.shape} and mask {mask.shape} do not match (..., N, 2) / "
                         "(..., N)")
    if edit.drop == "path":
        return np.zeros_like(path), np.zeros_like(mask)
    if edit.mirrors_path:
        path[..., 1] *= -1.0
    return path, mask


def edit_command(command: int, edit: NavigationEdit) -> int:
    return swap_command(command) if edit.swaps_command else int(command)


@runtime_checkable
class NavigationPlanner(Protocol):
    name: str

    def plan(self, observation: Observation, edit: NavigationEdit = FACTUAL) -> np.ndarray:
        """(8, 3) ego-frame plan with the navigation inputs edited."""
        ...


class IgnoresNavigation:
    """A planner that reads no navigation: its plan is the same under every edit."""

    def __init__(self, planner) -> None:
        self.planner = planner
        self.name = planner.name
        self.privileged = bool(getattr(planner, "privileged", False))

    def plan(self, observation: Observation, edit: NavigationEdit = FACTUAL) -> np.ndarray:
        return self.planner.plan(observation)


class _EditedModelInputs:
    """A TorchScriptPlanner (sng.eval.model_planner) with edited navigation inputs. The
    counterfactual is the shared feature builder's (``sng.features``,
    cpp/features/counterfactual.h: path y -> -y, the TBT mirrored at the Tbt level and re-rendered
    by the grammar, command left <-> right); a drop then zeroes the path and its mask or empties
    the text (bos, eos only). Factual plans are the planner's own."""

    def __init__(self, planner) -> None:
        for attr in ("inputs", "forward_inputs", "encoder"):
            if not hasattr(planner, attr):
                raise ValueError(f"{planner.name}: a model planner needs .{attr} for edits")
        self.planner = planner
        self.name = planner.name
        self.privileged = False

    def _edited(self, f: dict, edit: NavigationEdit) -> dict:
        return drop_navigation(f, edit.drop, self.planner.encoder.table)

    def plan(self, observation: Observation, edit: NavigationEdit = FACTUAL) -> np.ndarray:
        if edit.is_factual:
            return self.planner.plan(observation)
        f = self.planner.inputs(observation, counterfactual=edit.counterfactual)
        return self.planner.forward_inputs([self._edited(f, edit)])[0]

    def plan_edits(self, observation: Observation,
                   edits: list[NavigationEdit]) -> dict[NavigationEdit, np.ndarray]:
        """Plans for several edits in one batched forward pass: the images (every camera the
        model reads) are built once, the navigation once per edit."""
        if not edits:
            return {}
        factual = self.planner.inputs(observation)
        batch = []
        for edit in edits:
            f = self.planner.inputs(observation, counterfactual=edit.counterfactual,
                                    with_image=False)
            f.update({k: v for k, v in factual.items() if k.startswith("image")})  # cameras
            batch.append(self._edited(f, edit))
        return dict(zip(edits, self.planner.forward_inputs(batch)))


def navigation_planner(planner) -> NavigationPlanner | None:
    """The planner as a NavigationPlanner, or None when it has no counterfactual."""
    if getattr(planner, "takes_navigation_edits", False):
        return planner
    if (isinstance(planner, (ConstantVelocity, ExpertReplay))
            or getattr(planner, "reads_navigation", True) is False):
        return IgnoresNavigation(planner)
    if isinstance(planner, TorchScriptPlanner):
        return _EditedModelInputs(planner)
    return None
