"""The ``paper`` preset (Qwen2.5-0.5B + SigLIP-So400M/14 at 384 px dimensions, random weights):
build time, parameter count and one forward pass at batch 1 on this machine's CPU (GPU when
present, bf16 autocast). The paper reports 159.6 ms per plan on an RTX A6000.

    .venv/bin/python python/benchmarks/model_paper_preset.py [--repeats 1]
"""

from __future__ import annotations

import argparse
import sys
import time
from contextlib import nullcontext
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sng.models import build_model, preset  # noqa: E402
from sng.training.export import example_inputs  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=1,
                        help="timed forward passes at batch 1 (default 1)")
    args = parser.parse_args()
    device = torch.device("cuda" if torch.cuda.is_available() else "cpu")
    cfg = preset("paper")
    t = time.perf_counter()
    model = build_model(cfg).eval().to(device)
    build_s = time.perf_counter() - t
    params = sum(p.numel() for p in model.parameters())
    x = {k: v.to(device) for k, v in example_inputs(cfg, 1, seed=0).items()}
    auto = (lambda: torch.autocast("cuda", dtype=torch.bfloat16)) if device.type == "cuda" else (
        nullcontext)
    times = []
    with torch.no_grad():
        for _ in range(args.repeats + (1 if device.type == "cuda" else 0)):
            if device.type == "cuda":
                torch.cuda.synchronize()
            t = time.perf_counter()
            with auto():
                out = model(**x)
            if device.type == "cuda":
                torch.cuda.synchronize()
            times.append(time.perf_counter() - t)
    if device.type == "cuda":
        times = times[1:]
    print(f"torch {torch.__version__}, device {device}, threads {torch.get_num_threads()}")
    print(f"{'preset':8s} {'params':>14s} {'build s':>8s} {'forward ms':>11s} {'output':>12s}")
    print(f"{'paper':8s} {params:14,d} {build_s:8.1f} {min(times) * 1e3:11.1f} "
          f"{str(tuple(out.shape)):>12s}")


if __name__ == "__main__":
    main()
