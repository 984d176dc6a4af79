"""Navigation responsiveness: does the plan move when its navigation says the other way?

For a sample, the planner plans twice: with a factual and with a counterfactual navigation
(sng.eval.counterfactual). With y_f, y_cf the plans' lateral offsets at 4 s (ego frame, left
positive) and dy_ref the change the counterfactual asks for:
- follows: the plan changes side with the navigation, sign(y_cf) = sign(dy_ref) = -sign(y_f),
  and moves by at least `min_move_m` (|y_cf - y_f| >= 1 m);
- gain: (y_cf - y_f) / dy_ref (1 = moves as much as the navigation, 0 = ignores it).

dy_ref is -2 y_nav, y_nav the navigation path's lateral offset at the expert's 4 s arc length (the
route centerline at the ego's arc length plus the distance the expert travels in 4 s, in the ego
frame; the mirrored path's is -y_nav), for every mirror variant (for the text-only mirror, the
path the mirrored text describes); for the command swap it is -2 y_exp, the expert's own lateral
offset at 4 s. A sample counts for a variant (eligible) when the change asked for is clear:
|y_nav| (|y_exp| for the swap) >= `min_offset_m`; for text variants the mirrored TBT text differs
from the factual one (a text without "left"/"right" cannot be mirrored); for the swap the command
is left or right, on the side the expert goes.

Variants (the factual edit, the counterfactual edit):
- mirror: none / path + text mirrored, command swapped;
- mirror_path, mirror_text, swap_command: none / that input alone edited;
- text_alone: path dropped / path dropped, text mirrored (the text steers without the path);
- path_alone: text dropped / text dropped, path mirrored.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sng import core
from sng.enums import Command
from sng.eval.counterfactual import (
    FACTUAL,
    IgnoresNavigation,
    NavigationEdit,
    NavigationPlanner,
    mirror_text,
)
from sng.eval.path_oracle import expert_arc_lengths
from sng.eval.planners import Observation, check_plan
from sng.eval.route import RouteProgress
from sng.eval.scene import Scene
from sng.geometry import world_to_ego


@dataclass(frozen=True)
class Variant:
    name: str
    factual: NavigationEdit
    counterfactual: NavigationEdit
    reference: str           # "path": dy_ref = -2 y_nav; "expert": dy_ref = -2 y_exp
    needs_side_text: bool    # eligible only where the mirrored text differs


VARIANTS = (
    Variant("mirror", FACTUAL, NavigationEdit("mirror"), "path", False),
    Variant("mirror_path", FACTUAL, NavigationEdit("mirror_path"), "path", False),
    Variant("mirror_text", FACTUAL, NavigationEdit("mirror_text"), "path", True),
    Variant("swap_command", FACTUAL, NavigationEdit("swap_command"), "expert", False),
    Variant("text_alone", NavigationEdit(drop="path"), NavigationEdit("mirror_text", "path"),
            "path", True),
    Variant("path_alone", NavigationEdit(drop="text"), NavigationEdit("mirror_path", "text"),
            "path", False),
)
VARIANT_NAMES = tuple(v.name for v in VARIANTS)


@dataclass(frozen=True)
class ResponsivenessConfig:
    min_offset_m: float = 2.0   # |y_nav| or |y_exp| below this: the counterfactual is unclear
    min_move_m: float = 1.0     # a plan that follows moves at least this far at 4 s


@dataclass(frozen=True)
class NavigationReference:
    """What a sample's navigation asks for, independent of the planner."""
    nav_lateral_m: float        # y_nav: route centerline at the expert's 4 s arc length, ego y
    expert_lateral_m: float     # y_exp: expert's ego-frame y at 4 s
    command: int                # the SNG core's NAVSIM command (sng_t.COMMAND_*)
    text: str                   # the SNG core's TBT text

    def change(self, variant: Variant) -> float:
        """dy_ref [m]: the change of lateral offset at 4 s the counterfactual asks for."""
        y = self.expert_lateral_m if variant.reference == "expert" else self.nav_lateral_m
        return -2.0 * y

    def eligible(self, variant: Variant, cfg: ResponsivenessConfig) -> bool:
        y = self.expert_lateral_m if variant.reference == "expert" else self.nav_lateral_m
        if abs(y) < cfg.min_offset_m:
            return False
        if variant.needs_side_text and mirror_text(self.text) == self.text:
            return False
        if variant.counterfactual.swaps_command and variant.reference == "expert":
            side = Command.LEFT if y > 0 else Command.RIGHT
            return self.command == side
        return True


def navigation_reference(scene: Scene) -> NavigationReference:
    """y_nav, y_exp, command and text of a scene with its expert future."""
    if scene.expert is None:
        raise ValueError(f"scene {scene.scene_id}: responsiveness needs the expert future")
    route = RouteProgress(scene.route_xy, scene.ego_pose, scene.route_s, scene.maneuvers)
    s_target = min(route.s_ego + float(expert_arc_lengths(scene.expert)[-1]), route.length_m)
    point = np.asarray(route.route.PointAt(s_target), float)
    y_nav = float(world_to_ego(point, scene.ego_pose)[1])
    out = core.ComputeSngBatch(route.route, scene.ego_pose[None], np.array([scene.speed_mps]),
                               core.SngParams(), s_hints=np.array([route.s_ego]))
    return NavigationReference(y_nav, float(scene.expert[-1, 1]), int(out["command"][0]),
                               str(out["text"][0]))


def response(factual_plan: np.ndarray, counterfactual_plan: np.ndarray, change_m: float,
             cfg: ResponsivenessConfig | None = None) -> tuple[bool, float]:
    """(follows, gain) of one pair of plans (8, 3) for the asked change dy_ref != 0."""
    cfg = cfg or ResponsivenessConfig()
    if not np.isfinite(change_m) or change_m == 0.0:
        raise ValueError(f"change_m must be finite and non-zero, got {change_m}")
    y_f, y_cf = float(factual_plan[-1, 1]), float(counterfactual_plan[-1, 1])
    moved = y_cf - y_f
    side = np.sign(change_m)
    follows = bool(np.sign(y_cf) == side and np.sign(y_f) == -side
                   and abs(moved) >= cfg.min_move_m)
    return follows, moved / change_m + 0.0   # + 0.0: no -0.0 in reports


def sample_responsiveness(planner: NavigationPlanner, observation: Observation,
                          reference: NavigationReference,
                          cfg: ResponsivenessConfig | None = None,
                          plans: dict[NavigationEdit, np.ndarray] | None = None) -> dict:
    """Per-variant {eligible, follows, gain} of one sample. `plans` caches plans by edit
    (the factual plan, when the caller has it); planners that ignore navigation plan once."""
    cfg = cfg or ResponsivenessConfig()
    plans = {} if plans is None else plans
    ignores = isinstance(planner, IgnoresNavigation)
    eligible = [v for v in VARIANTS if reference.eligible(v, cfg)]
    needed = [FACTUAL] if ignores else list(dict.fromkeys(
        e for v in eligible for e in (v.factual, v.counterfactual)))
    missing = [e for e in needed if e not in plans]
    if hasattr(planner, "plan_edits"):
        plans.update(planner.plan_edits(observation, missing))
    else:
        plans.update({e: planner.plan(observation, e) for e in missing})
    for e in missing:
        plans[e] = check_plan(plans[e], planner.name)

    def plan(edit: NavigationEdit) -> np.ndarray:
        return plans[FACTUAL if ignores else edit]

    out = {v.name: {"eligible": False, "follows": False, "gain": 0.0} for v in VARIANTS}
    for v in eligible:
        follows, gain = response(plan(v.factual), plan(v.counterfactual), reference.change(v),
                                 cfg)
        out[v.name] = {"eligible": True, "follows": follows, "gain": gain}
    return out


def aggregate_responsiveness(rows: list[dict]) -> dict:
    """rows: sample_responsiveness outputs -> per variant n, follows rate, mean gain."""
    out = {}
    for name in VARIANT_NAMES:
        el = [r[name] for r in rows if r[name]["eligible"]]
        out[name] = {"n": len(el),
                     "follows": float(np.mean([e["follows"] for e in el])) if el else float("nan"),
                     "gain": float(np.mean([e["gain"] for e in el])) if el else float("nan")}
    return out
