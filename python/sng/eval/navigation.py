"""Navigation-following metrics, the project's addition to the benchmarks: does the plan follow
the route it was given?

- route adherence: share of the plan's poses inside the route's lane corridor
  (|lateral offset from the route centerline| <= corridor_half_width_m);
- wrong branch: at a branching maneuver (turn, U-turn, keep left/right, roundabout, straight
  through a junction; the next one ahead, or one up to behind_m behind while the ego is inside
  the junction) that the plan reaches, a pose past the maneuver point lies farther than
  branch_tolerance_m from the route: the plan took another branch. Plans that stop before the
  maneuver are undecided and not counted;
- success: all poses in the corridor and no wrong branch, grouped by the type of the next
  maneuver ahead (the TBT current action).
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import asdict, dataclass

import numpy as np

from sng.enums import Action, names
from sng.eval.route import RouteProgress
from sng.eval.scene import Scene
from sng.geometry import ego_to_world
from sng.sample import MAN_ACTION, MAN_S

ACTION_NAMES = names(Action)      # {3: "turn_left", ...}
BRANCHING_ACTIONS = frozenset(a for a in Action if a not in (Action.UNKNOWN, Action.NONE))


@dataclass(frozen=True)
class NavigationConfig:
    corridor_half_width_m: float = 1.75   # half a 3.5 m lane: poses beyond left the route's lane
    branch_tolerance_m: float = 3.0       # past a maneuver, farther than this = another branch
    reach_margin_m: float = 3.0           # the plan must travel this far past the maneuver point
    lookahead_m: float = 150.0            # next maneuver searched this far ahead
    behind_m: float = 20.0                # ... and this far behind (the ego inside the junction)


@dataclass
class NavigationResult:
    adherence: float            # share of poses in the route corridor
    maneuver: str               # next maneuver ahead ("none" if none within lookahead)
    maneuver_distance_m: float  # arc length to it (inf if none)
    branch_decided: bool        # the plan reached past a branching maneuver
    wrong_branch: bool
    success: bool

    def as_dict(self) -> dict:
        return asdict(self)


def next_maneuver(maneuvers: np.ndarray, s_ego: float, lookahead_m: float,
                  behind_m: float = 0.0) -> tuple[int, float]:
    """(action, arc length) of the first maneuver after s_ego - behind_m within lookahead_m
    ahead, or (ACTION_NONE, inf)."""
    if len(maneuvers):
        ahead = maneuvers[(maneuvers[:, MAN_S] >= s_ego - behind_m)
                          & (maneuvers[:, MAN_S] <= s_ego + lookahead_m)]
        if len(ahead):
            first = ahead[np.argmin(ahead[:, MAN_S])]
            return int(first[MAN_ACTION]), float(first[MAN_S])
    return 1, float("inf")


def navigation_following(scene: Scene, plan: np.ndarray,
                         config: NavigationConfig | None = None) -> NavigationResult:
    """Navigation metrics of one ego-frame plan (8, 3) in a scene."""
    cfg = config or NavigationConfig()
    plan = np.asarray(plan, dtype=float)
    if plan.ndim != 2 or plan.shape[1] != 3 or not np.all(np.isfinite(plan)):
        raise ValueError(f"plan must be a finite (T, 3) array, got shape {plan.shape}")
    route = RouteProgress(scene.route_xy, scene.ego_pose, scene.route_s, scene.maneuvers)
    world = ego_to_world(plan, scene.ego_pose)
    _, lat = route.s_and_lateral(world)
    adherence = float(np.mean(np.abs(lat) <= cfg.corridor_half_width_m)) if len(plan) else 0.0
    action, s_man = next_maneuver(scene.maneuvers, route.s_ego, cfg.lookahead_m, cfg.behind_m)
    travelled = float(np.sum(np.linalg.norm(np.diff(
        np.concatenate([np.zeros((1, 2)), plan[:, :2]]), axis=0), axis=1)))
    decided = (action in BRANCHING_ACTIONS
               and travelled >= max(s_man - route.s_ego, 0.0) + cfg.reach_margin_m)
    wrong = False
    if decided:
        # Poses the plan reaches after covering the distance to the maneuver.
        steps = np.linalg.norm(np.diff(np.concatenate([np.zeros((1, 2)), plan[:, :2]]), axis=0),
                               axis=1)
        past = np.cumsum(steps) >= max(s_man - route.s_ego, 0.0) + cfg.reach_margin_m
        wrong = bool(np.any(np.abs(lat[past]) > cfg.branch_tolerance_m))
    success = adherence == 1.0 and not wrong
    return NavigationResult(adherence, ACTION_NAMES.get(action, str(action)),
                            s_man - route.s_ego, bool(decided), wrong, success)


def aggregate_navigation(results: list[NavigationResult]) -> dict:
    """Mean adherence, wrong-branch rate over decided branches, success overall and per type."""
    if not results:
        return {"scenes": 0, "route_adherence": float("nan"), "wrong_branch_rate": float("nan"),
                "branches_decided": 0, "success_rate": float("nan"), "success_by_maneuver": {}}
    decided = [r for r in results if r.branch_decided]
    by_type: dict[str, list[bool]] = defaultdict(list)
    for r in results:
        by_type[r.maneuver].append(r.success)
    return {
        "scenes": len(results),
        "route_adherence": float(np.mean([r.adherence for r in results])),
        "wrong_branch_rate": (float(np.mean([r.wrong_branch for r in decided])) if decided
                              else float("nan")),
        "branches_decided": len(decided),
        "success_rate": float(np.mean([r.success for r in results])),
        "success_by_maneuver": {k: {"n": len(v), "success_rate": float(np.mean(v))}
                                for k, v in sorted(by_type.items())},
    }
