"""PDM score and navigation following of the plans a planner made while driving (closed loop).

A closed-loop run replans at 2 Hz. Each replan's scene is scored as NAVSIM scores a log
sample: the objects' futures are where each object really was at the next 8 replans (0.5 s
apart: NAVSIM's non-reactive agents), NaN where it was no longer seen, and the plan is scored
against the PDM-Closed reference with the same metrics as open loop. Used by the closed-loop
suite (``closed_loop.run_route``) and the runtime demo (``sng.runtime.demo``).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from sng.eval.navigation import aggregate_navigation, navigation_following
from sng.eval.reference import ReferencePlanner
from sng.eval.scene import Scene
from sng.sample import FUTURE_POSES
from sng.world.scene import object_futures

SUB_METRICS = ("pdms", "nc", "dac", "ttc", "ep", "c")


def with_object_futures(scenes: list[Scene]) -> list[Scene]:
    """Each scene with objects_future = each object's (x, y, yaw) in the next FUTURE_POSES
    scenes of the list (consecutive replans, 0.5 s apart), NaN where it was not seen or from
    a teleport on (``sng.world.scene.object_futures``, as the datasets' futures)."""
    out = []
    for k, sc in enumerate(scenes):
        fut = np.full((len(sc.objects), FUTURE_POSES, 3), np.nan)
        later = [s.objects for s in scenes[k + 1:k + 1 + FUTURE_POSES]]
        if later and len(sc.objects):
            fut[:, :len(later)] = object_futures(sc.objects, later)
        out.append(replace(sc, objects_future=fut))
    return out


def score_replans(scenes: list[Scene], plans: list[np.ndarray],
                  valid: list[bool] | None = None) -> dict:
    """PDM sub-metrics (mean over the valid replans, NaN when there is none), their per-replan
    values, and navigation following of the valid plans.

    `scenes[k]` is the scene the planner saw at replan k (no futures needed), `plans[k]` its
    (8, 3) ego-frame plan; `valid[k]` False leaves replan k out (an invalid runtime output)."""
    if len(scenes) != len(plans):
        raise ValueError(f"score_replans: {len(scenes)} scenes but {len(plans)} plans")
    valid = [True] * len(scenes) if valid is None else list(valid)
    if len(valid) != len(scenes):
        raise ValueError(f"score_replans: {len(scenes)} scenes but {len(valid)} valid flags")
    full = with_object_futures(scenes)
    keep = [k for k in range(len(scenes)) if valid[k]]
    results = ReferencePlanner().score_many_with_reference(
        [full[k] for k in keep], [np.asarray(plans[k], float)[None] for k in keep])
    per = {name: [float(getattr(r, name)[0]) for r in results] for name in SUB_METRICS}
    mean = {name: float(np.mean(v)) if v else float("nan") for name, v in per.items()}
    nav = aggregate_navigation([navigation_following(full[k], np.asarray(plans[k], float))
                                for k in keep])
    return {"plans_scored": len(keep), "pdm": mean, "per_replan": per, "navigation": nav}
