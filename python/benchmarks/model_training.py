"""Training throughput (samples/s, forward + backward + AdamW step) on synthetic batches.

    .venv/bin/python python/benchmarks/model_training.py [--steps 10] [--batch 32] [--threads 2]

Target (issue 7): tiny SNG-VLA >= 50 samples/s on this 2-core CPU. Data loading is excluded
(the world dataset's JPEG decode + SNG adds ~1 ms/sample in worker processes); the ego-MLP row
is the baseline of the same run.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sng.models import build_model, preset  # noqa: E402
from sng.training.export import example_inputs  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--steps", type=int, default=10)
    parser.add_argument("--batch", type=int, default=32)
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    rows = []
    for label, kw in [("ego_mlp (command)", {"arch": "ego_mlp", "navigation": "command"}),
                      ("transfuser (command)", {"arch": "transfuser", "navigation": "command"}),
                      ("transfuser + SNG", {"arch": "transfuser", "navigation": "path_tbt"}),
                      ("sng_vla tiny (path_tbt)", {})]:
        cfg = preset("tiny", **kw)
        model = build_model(cfg).train()
        opt = torch.optim.AdamW(model.parameters(), lr=1e-4)
        x = example_inputs(cfg, args.batch, seed=0)
        target = torch.randn(args.batch, 8, 3)

        def step() -> None:
            loss = (model(**x) - target).abs().mean()
            opt.zero_grad()
            loss.backward()
            opt.step()
        step()
        t = time.perf_counter()
        for _ in range(args.steps):
            step()
        rows.append((label, args.batch * args.steps / (time.perf_counter() - t)))
    print(f"torch {torch.__version__}, {args.threads} threads, batch {args.batch}, "
          f"{args.steps} steps")
    print(f"{'variant':28s} {'samples/s':>10s} {'vs ego_mlp':>10s}")
    for label, rate in rows:
        print(f"{label:28s} {rate:10.1f} {rate / rows[0][1]:10.3f}")


if __name__ == "__main__":
    main()
