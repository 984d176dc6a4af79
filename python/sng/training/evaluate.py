"""Open-loop evaluation of an exported planner file on a split of the world dataset, using only
what the file carries (metadata config, token table, preprocessing), as a runtime would:

    python -m sng.training.evaluate --model ../models/sng_vla_tiny.pt --split test

Prints and returns L2 (1/2/3/4 s, mean), route leaving and the wrong-branch rate at junction /
roundabout samples (metrics.py, the training-time proxy), and under ``navigation`` the
evaluation engineer's navigation-following metrics (sng.eval.navigation: route adherence,
wrong-branch rate over plans that reach a branching maneuver, success by maneuver type), and the
same for the expert's own trajectory as a reference. Under ``responsiveness``: on the samples
where the expert decides a branch, the share of plans that follow a counterfactual navigation
and their gain, per variant (sng.eval.responsiveness: mirror, mirror_path, mirror_text,
swap_command, text_alone, path_alone), built by the evaluation's model planner.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import torch
from torch.utils.data import DataLoader, default_collate

import sng
from sng.eval.counterfactual import navigation_planner
from sng.eval.model_planner import TorchScriptPlanner
from sng.eval.navigation import aggregate_navigation, navigation_following
from sng.eval.planners import Observation
from sng.eval.responsiveness import (
    aggregate_responsiveness,
    navigation_reference,
    sample_responsiveness,
)
from sng.eval.scene import Scene
from sng.models import ModelConfig, input_names
from sng.training import metrics
from sng.training.export import read_extra_files
from sng.training.world_data import FeatureTransform, _Subset, data_hash
from sng.world.dataset import SampleDataset


def evaluate_file(model_path: str | Path, root: str | Path, split: str, max_samples: int = 0,
                  batch_size: int = 32, workers: int = 1, responsiveness: bool = True) -> dict:
    meta, table = read_extra_files(model_path)
    cfg = ModelConfig.from_dict(meta["config"])
    model = torch.jit.load(str(model_path)).eval()
    planner = navigation_planner(TorchScriptPlanner(model_path)) if responsiveness else None
    transform = FeatureTransform(cfg, table, False)
    root = sng.repo_path(root)
    ds = _Subset(SampleDataset(root, split, _WithSample(transform)), max_samples)
    loader = DataLoader(ds, batch_size=batch_size, num_workers=workers, collate_fn=_collate)
    sums: dict[str, float] = {}
    count = 0
    nav, nav_expert, resp = [], [], []
    with torch.no_grad():
        for batch, samples in loader:
            pred = model(*(batch[k] for k in input_names(cfg)))
            for k, v in metrics.summarize(pred, batch).items():
                sums[k] = sums.get(k, 0.0) + float(v.sum())
            for plan, sample in zip(pred.double().numpy(), samples):
                scene = Scene.from_sample(sample)
                nav.append(navigation_following(scene, plan))
                expert = navigation_following(scene, sample.future)
                nav_expert.append(expert)
                if planner is not None and expert.branch_decided:
                    resp.append(sample_responsiveness(planner, Observation.from_scene(
                        scene, sample), navigation_reference(scene)))
            count += len(pred)
    out = metrics.finalize(sums, count)
    out["navigation"] = aggregate_navigation(nav)
    out["navigation_expert"] = aggregate_navigation(nav_expert)
    if planner is not None:
        out["responsiveness"] = {"samples": len(resp), **aggregate_responsiveness(resp)}
    out.update(model=meta["name"], split=split, data_root=str(root), data_hash=data_hash(root))
    return out


class _WithSample:
    """Transform that keeps the raw sample beside its features (for scene-level metrics)."""

    def __init__(self, transform: FeatureTransform) -> None:
        self.transform = transform

    def __call__(self, sample: object) -> tuple:
        return self.transform(sample), sample


def _collate(items: list[tuple]) -> tuple:
    return default_collate([f for f, _ in items]), [s for _, s in items]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--model", required=True, help="exported TorchScript model (models/<name>.pt)")
    p.add_argument("--root", default="data/sng-default",
                   help="world dataset folder; a relative path is relative to the repository root")
    p.add_argument("--split", default="val", choices=("train", "val", "test"),
                   help="dataset split to evaluate")
    p.add_argument("--max-samples", type=int, default=0,
                   help="at most this many samples, spread evenly (0 = all)")
    p.add_argument("--threads", type=int, default=1, help="torch threads")
    p.add_argument("--out", help="write the result as JSON here too")
    p.add_argument("--no-responsiveness", action="store_true",
                   help="skip the counterfactual-navigation plans (faster)")
    args = p.parse_args(argv)
    torch.set_num_threads(args.threads)
    result = evaluate_file(args.model, args.root, args.split, args.max_samples,
                           responsiveness=not args.no_responsiveness)
    text = json.dumps(result, indent=1)
    print(text)
    if args.out:
        Path(args.out).write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
