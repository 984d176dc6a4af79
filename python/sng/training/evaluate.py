"""Open-loop evaluation of an exported planner file on a split of the world dataset, using only
what the file carries (metadata config, token table, preprocessing), as a runtime would:

    python -m sng.training.evaluate --model ../models/sng_vla_tiny.pt --split test

Prints and returns L2 (1/2/3/4 s, mean), route leaving and the wrong-branch rate at junction /
roundabout samples (metrics.py).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import torch
from torch.utils.data import DataLoader

from sng.models import INPUT_NAMES, ModelConfig
from sng.training import metrics
from sng.training.export import read_extra_files
from sng.training.world_data import FeatureTransform, _Subset


def evaluate_file(model_path: str | Path, root: str | Path, split: str, max_samples: int = 0,
                  batch_size: int = 32, workers: int = 1) -> dict:
    from sng.world.dataset import SampleDataset
    meta, table = read_extra_files(model_path)
    cfg = ModelConfig.from_dict(meta["config"])
    model = torch.jit.load(str(model_path)).eval()
    ds = _Subset(SampleDataset(root, split, FeatureTransform(cfg, table, False)), max_samples)
    loader = DataLoader(ds, batch_size=batch_size, num_workers=workers)
    sums: dict[str, float] = {}
    count = 0
    with torch.no_grad():
        for batch in loader:
            pred = model(*(batch[k] for k in INPUT_NAMES))
            for k, v in metrics.summarize(pred, batch).items():
                sums[k] = sums.get(k, 0.0) + float(v.sum())
            count += len(pred)
    out = metrics.finalize(sums, count)
    out.update(model=meta["name"], split=split, data_root=str(root))
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--model", required=True)
    p.add_argument("--root", default="/work/data/sng-default")
    p.add_argument("--split", default="val", choices=("train", "val", "test"))
    p.add_argument("--max-samples", type=int, default=0)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--out", help="write the result as JSON here too")
    args = p.parse_args(argv)
    torch.set_num_threads(args.threads)
    result = evaluate_file(args.model, args.root, args.split, args.max_samples)
    text = json.dumps(result, indent=1)
    print(text)
    if args.out:
        Path(args.out).write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
