"""Planner inference latency at batch 1 on one CPU thread (eager and TorchScript), per variant.

    .venv/bin/python python/benchmarks/model_inference.py [--repeats 50]

Target (issue 7): tiny SNG-VLA eager <= 30 ms. The ego-MLP row is the floor measured in the
same run; ratios are against it.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sng.models import INPUT_NAMES, build_model, preset  # noqa: E402
from sng.training.export import example_inputs  # noqa: E402


def time_ms(fn, repeats: int) -> float:
    for _ in range(5):
        fn()
    samples = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        samples.append((time.perf_counter() - t) * 1e3)
    return statistics.median(samples)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=50,
                        help="timed forward passes per variant and mode (default 50)")
    args = parser.parse_args()
    torch.set_num_threads(1)
    rows = []
    for label, kw in [("ego_mlp (command)", {"arch": "ego_mlp", "navigation": "command"}),
                      ("transfuser (command)", {"arch": "transfuser", "navigation": "command"}),
                      ("transfuser + SNG", {"arch": "transfuser", "navigation": "path_tbt"}),
                      ("sng_vla tiny (path_tbt)", {}),
                      ("sng_vla tiny (command)", {"navigation": "command"})]:
        cfg = preset("tiny", **kw)
        model = build_model(cfg).eval()
        x = example_inputs(cfg, 1, seed=0)
        args_t = tuple(x[k] for k in INPUT_NAMES)
        with torch.no_grad():
            traced = torch.jit.trace(model, args_t, check_trace=False)
            # timed now, inside this iteration: the defaults bind this iteration's model
            eager = time_ms(lambda model=model, x=x: model(**x), args.repeats)
            script = time_ms(lambda traced=traced, args_t=args_t: traced(*args_t), args.repeats)
        params = sum(p.numel() for p in model.parameters())
        rows.append((label, params, eager, script))
    base = rows[0][2]
    print(f"torch {torch.__version__}, 1 thread, batch 1, median of {args.repeats}")
    print(f"{'variant':28s} {'params':>10s} {'eager ms':>9s} {'script ms':>9s} {'x ego_mlp':>9s}")
    for label, params, eager, script in rows:
        print(f"{label:28s} {params:10,d} {eager:9.2f} {script:9.2f} {eager / base:9.1f}")


if __name__ == "__main__":
    main()
