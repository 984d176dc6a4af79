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
edit; a TorchScript model file gets its inputs edited between input building and the forward
pass (`_EditedModelInputs`, until the shared feature builder takes the counterfactual itself);
any other planner has no counterfactual (None), and its responsiveness is not reported.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from sng.eval.planners import ConstantVelocity, ExpertReplay, Observation

COUNTERFACTUALS = ("none", "mirror", "mirror_path", "mirror_text", "swap_command")
DROPS = ("none", "path", "text")

# sng_t.COMMAND_* (lcm_types/sng_t.lcm): left, forward, right, unknown
COMMAND_LEFT, COMMAND_FORWARD, COMMAND_RIGHT, COMMAND_UNKNOWN = range(4)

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
    return {COMMAND_LEFT: COMMAND_RIGHT, COMMAND_RIGHT: COMMAND_LEFT}.get(int(command),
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


class _EditedModule:
    """Stands in for a TorchScript module during one plan: edits path, mask and command."""

    def __init__(self, module, edit: NavigationEdit) -> None:
        self.module, self.edit = module, edit

    def __call__(self, tbt_ids, tbt_mask, path, path_mask, command, image, ego):
        import torch

        p, m = edit_path(path.numpy(), path_mask.numpy(), self.edit)
        c = torch.tensor([edit_command(int(v), self.edit) for v in command.tolist()],
                         dtype=command.dtype)
        return self.module(tbt_ids, tbt_mask, torch.tensor(p, dtype=path.dtype),
                           torch.tensor(m, dtype=path_mask.dtype), c, image, ego)


class _EditedEncoder:
    """Stands in for the token-table encoder during one plan: edits the TBT text."""

    def __init__(self, encoder, edit: NavigationEdit) -> None:
        self.encoder, self.edit = encoder, edit

    def encode(self, text: str):
        return self.encoder.encode(edit_text(text, self.edit))


class _EditedModelInputs:
    """A TorchScriptPlanner (sng.eval.model_planner) with edited navigation inputs. The inputs
    are built by the planner itself (SNG core, token table, image preprocessing); the edit is
    applied to the built text, path, mask and command just before the forward pass, so that
    factual plans are the planner's own. When the shared feature builder takes the
    counterfactual, this class becomes a call of the builder with `edit`."""

    def __init__(self, planner) -> None:
        for attr in ("module", "encoder"):
            if not hasattr(planner, attr):
                raise ValueError(f"{planner.name}: a model planner needs .{attr} for edits")
        self.planner = planner
        self.name = planner.name
        self.privileged = False

    @contextmanager
    def _swapped(self, module, encoder) -> Iterator[None]:
        saved = self.planner.module, self.planner.encoder
        self.planner.module, self.planner.encoder = module, encoder
        try:
            yield
        finally:
            self.planner.module, self.planner.encoder = saved

    def plan(self, observation: Observation, edit: NavigationEdit = FACTUAL) -> np.ndarray:
        if edit.is_factual:
            return self.planner.plan(observation)
        with self._swapped(_EditedModule(self.planner.module, edit),
                           _EditedEncoder(self.planner.encoder, edit)):
            return self.planner.plan(observation)

    def plan_edits(self, observation: Observation,
                   edits: list[NavigationEdit]) -> dict[NavigationEdit, np.ndarray]:
        """Plans for several edits in one batched forward pass: the planner builds its inputs
        once (recorded instead of run), the edits are applied to copies of them."""
        import torch

        if not edits:
            return {}
        recorder, text = _Recorder(), _TextRecorder(self.planner.encoder)
        with self._swapped(recorder, text):
            self.planner.plan(observation)
        tbt_ids, tbt_mask, path, path_mask, command, image, ego = recorder.inputs
        batch = [[], [], [], [], []]
        for edit in edits:
            ids, mask = self.planner.encoder.encode(edit_text(text.text, edit))
            p, m = edit_path(path[0].numpy(), path_mask[0].numpy(), edit)
            for lst, v in zip(batch, (ids, mask, p, m, edit_command(int(command[0]), edit))):
                lst.append(v)
        n = len(edits)
        with torch.no_grad():
            out = self.planner.module(
                torch.tensor(batch[0], dtype=tbt_ids.dtype),
                torch.tensor(batch[1], dtype=tbt_mask.dtype),
                torch.tensor(np.stack(batch[2]), dtype=path.dtype),
                torch.tensor(np.stack(batch[3]), dtype=path_mask.dtype),
                torch.tensor(batch[4], dtype=command.dtype),
                image.expand(n, *image.shape[1:]), ego.expand(n, *ego.shape[1:]))
        plans = out.double().numpy()
        if plans.shape != (n, 8, 3):
            raise ValueError(f"{self.name}: output shape {plans.shape}, expected ({n}, 8, 3)")
        return dict(zip(edits, plans))


class _Recorder:
    """Stands in for the module: keeps the inputs, returns a zero plan."""

    inputs: tuple = ()

    def __call__(self, *inputs):
        import torch

        self.inputs = inputs
        return torch.zeros(inputs[0].shape[0], 8, 3)


class _TextRecorder:
    """Stands in for the encoder: keeps the text, encodes it unchanged."""

    text = ""

    def __init__(self, encoder) -> None:
        self.encoder = encoder

    def encode(self, text: str):
        self.text = text
        return self.encoder.encode(text)


def navigation_planner(planner) -> NavigationPlanner | None:
    """The planner as a NavigationPlanner, or None when it has no counterfactual."""
    if getattr(planner, "takes_navigation_edits", False):
        return planner
    if (isinstance(planner, (ConstantVelocity, ExpertReplay))
            or getattr(planner, "reads_navigation", True) is False):
        return IgnoresNavigation(planner)
    from sng.eval.model_planner import TorchScriptPlanner

    if isinstance(planner, TorchScriptPlanner):
        return _EditedModelInputs(planner)
    return None
