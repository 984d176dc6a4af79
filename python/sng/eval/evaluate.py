"""Open-loop evaluation of planners on scenes: PDM score, navigation following, L2."""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field

import numpy as np
from tqdm import tqdm

from sng.eval.navigation import aggregate_navigation, navigation_following
from sng.eval.openloop import openloop_l2
from sng.eval.planners import Observation, Planner, check_plan
from sng.eval.reference import ReferencePlanner
from sng.eval.scene import Scene
from sng.sample import Sample

PDM_KEYS = ("nc", "dac", "ttc", "c", "ep", "pdms")


@dataclass
class PlannerReport:
    name: str
    summary: dict
    per_scene: list[dict] = field(default_factory=list)
    plans: list[np.ndarray] = field(default_factory=list)        # (8, 3) ego frame
    simulated: list[np.ndarray] = field(default_factory=list)    # (T+1, 3) world frame


def evaluate_open_loop(scenes: list[Scene], planners: list[Planner],
                       samples: list[Sample] | None = None,
                       reference: ReferencePlanner | None = None,
                       progress: bool = False) -> list[PlannerReport]:
    """Each planner plans every scene once; its plans are scored against the logged future.
    ``progress``: a progress bar per planner and one line when it is scored (stderr)."""
    reference = reference or ReferencePlanner()
    if samples is not None and len(samples) != len(scenes):
        raise ValueError(f"samples: {len(samples)} for {len(scenes)} scenes")
    reports = []
    for planner in planners:
        privileged = bool(getattr(planner, "privileged", False))
        plans = []
        t0 = time.perf_counter()
        for i, scene in enumerate(tqdm(scenes, desc=f"plan {planner.name}", unit="scene",
                                       disable=not progress, mininterval=2.0, file=sys.stderr)):
            obs = Observation.from_scene(scene, samples[i] if samples else None, privileged)
            plans.append(check_plan(planner.plan(obs), planner.name))
        t1 = time.perf_counter()
        results = reference.score_many_with_reference(scenes, plans)
        if progress:
            print(f"[openloop] {planner.name}: {len(scenes)} scenes planned in {t1 - t0:.0f} s, "
                  f"scored in {time.perf_counter() - t1:.0f} s", file=sys.stderr, flush=True)
        rows, nav = [], []
        for scene, plan, res in zip(scenes, plans, results):
            n = navigation_following(scene, plan)
            nav.append(n)
            row = {"scene_id": scene.scene_id, "tags": list(scene.tags), **res.row(0),
                   **{f"nav_{k}": v for k, v in n.as_dict().items()}}
            if scene.expert is not None:
                row["l2_avg"] = openloop_l2(plan[None], scene.expert[None])["l2_avg"]
            rows.append(row)
        summary = {k: float(np.mean([r[k] for r in rows])) if rows else float("nan")
                   for k in PDM_KEYS}
        summary["scenes"] = len(rows)
        summary["navigation"] = aggregate_navigation(nav)
        with_expert = [(p, s.expert) for p, s in zip(plans, scenes) if s.expert is not None]
        if with_expert:
            summary["openloop"] = openloop_l2(np.stack([p for p, _ in with_expert]),
                                              np.stack([e for _, e in with_expert]))
        reports.append(PlannerReport(planner.name, summary, rows, plans,
                                     [r.world_poses[0] for r in results]))
    return reports
