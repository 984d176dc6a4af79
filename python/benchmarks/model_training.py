"""Training throughput of the same model with and without the training cache, in one run.

    PYTHONPATH=python .venv/bin/python python/benchmarks/model_training.py \
        [--data DIR] [--models sng_vla,transfuser,ego_mlp] [--steps 12] [--rounds 2] \
        [--batch 32] [--threads 1] [--workers 0] [--out runs/bench/model_training.json]

For each model, on the train split of a world dataset (``--data``; without a manifest there, a
small one is generated with ``sng-world generate`` first):

- ``today``: ``SampleDataset`` + ``FeatureTransform`` (each sample unpickled from its shard, its
  JPEG decoded, SNG on the fly) through a DataLoader with ``--workers`` processes, then forward,
  backward, AdamW step, as ``train.py`` with ``data.cache=false``;
- ``cache``: the same with the memory-mapped cache (``data.cache=true``, built before timing);
- ``model_only``: the same steps on one preloaded batch, the ceiling of both;
- ``data_today`` / ``data_cache``: the two input pipelines alone (no model).

Rounds alternate today / cache so that both see the same load. Reported per row: wall
samples/s (median over rounds) and CPU ms per sample (this process plus its DataLoader workers:
the figure that other load on a shared machine inflates least). The JSON carries the machine's
load average before and after. Target (issue 18): cache >= 2x today's samples/s for the same
model.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import sng  # noqa: E402
from sng.features import preprocessing_spec  # noqa: E402
from sng.models import INPUT_NAMES, build_model, preset  # noqa: E402
from sng.models.tokenizer import TbtTokenizer  # noqa: E402
from sng.training import cache  # noqa: E402
from sng.training.data import CachedWorldSplit, WorldSplit  # noqa: E402
from sng.training.sampler import EpochBatchSampler  # noqa: E402
from sng.training.tbt_corpus import tokenizer_corpus  # noqa: E402
from sng.training.world_data import FeatureTransform  # noqa: E402

MODELS = {"sng_vla": {"arch": "sng_vla", "navigation": "path_tbt"},
          "transfuser": {"arch": "transfuser", "navigation": "command"},
          "ego_mlp": {"arch": "ego_mlp", "navigation": "command"}}
TARGET_RATIO = 2.0


def cpu_s() -> float:
    """CPU seconds of this process and of its reaped children (DataLoader workers)."""
    c = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + c.ru_utime + c.ru_stime


def loader(ds: torch.utils.data.Dataset, batch: int, workers: int, epoch: int) -> object:
    sampler = EpochBatchSampler(len(ds), batch, seed=0)
    sampler.set_epoch(epoch)
    return torch.utils.data.DataLoader(ds, batch_sampler=sampler, num_workers=workers)


def timed(steps: int, batches: object, step: object) -> dict:
    """Run ``step`` on ``steps`` batches after one warm-up batch; wall and CPU per sample."""
    it = iter(batches)
    step(next(it))
    n, t0, c0 = 0, time.perf_counter(), cpu_s()
    for _ in range(steps):
        b = next(it)
        step(b)
        n += len(b["future"])
    del it                                   # joins the workers, so their CPU time is reaped
    wall, cpu = time.perf_counter() - t0, cpu_s() - c0
    return {"samples_per_s": n / wall, "cpu_ms_per_sample": 1e3 * cpu / n}


def summarize(rows: list[dict]) -> dict:
    return {k: statistics.median(r[k] for r in rows) for k in rows[0]} | {"rounds": len(rows)}


def ensure_dataset(root: Path) -> None:
    if (root / "manifest.json").is_file():
        return
    print(f"no dataset at {root}: generating a small one (sng-world generate)", flush=True)
    subprocess.run([sys.executable, "-m", "sng.world.cli", "generate", "--out", str(root),
                    "--scenes", "6", "--seed", "0", "--workers", "1", "--quiet"], check=True)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--data", type=Path, default=sng.repo_path("data/sng-default"),
                   help="world dataset; generated small when it has no manifest "
                        "(default: data/sng-default)")
    p.add_argument("--cache-dir", default="", help="cache root (default: <data>/cache)")
    p.add_argument("--models", default="sng_vla,transfuser,ego_mlp",
                   help="comma-separated models to time (default %(default)s)")
    p.add_argument("--steps", type=int, default=12, help="timed steps per round (default 12)")
    p.add_argument("--rounds", type=int, default=2,
                   help="rounds per case, best kept (default %(default)s)")
    p.add_argument("--batch", type=int, default=32, help="batch size (default %(default)s)")
    p.add_argument("--threads", type=int, default=1, help="torch CPU threads (default %(default)s)")
    p.add_argument("--workers", type=int, default=0, help="DataLoader worker processes (default 0)")
    p.add_argument("--out", type=Path, default=sng.repo_path("runs/bench/model_training.json"),
                   help="JSON with the measured rates (default: runs/bench/model_training.json)")
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    load_start = os.getloadavg()
    ensure_dataset(args.data)
    table = TbtTokenizer.train(tokenizer_corpus(seed=0), 32).token_table()
    result: dict = {"benchmark": "model_training", "torch": torch.__version__,
                    "cpus": os.cpu_count(), "threads": args.threads, "workers": args.workers,
                    "batch": args.batch, "steps": args.steps, "data": str(args.data),
                    "target_ratio": TARGET_RATIO, "models": {}}
    for name in args.models.split(","):
        cfg = preset("tiny", **MODELS[name])
        t0 = time.perf_counter()
        out = cache.ensure_cache(args.data, preprocessing_spec(cfg.vision), ("front",),
                                 ("train",), args.cache_dir)
        result.setdefault("cache_ready_s", time.perf_counter() - t0)
        ft = FeatureTransform(cfg, table, True)
        splits = {"today": WorldSplit(args.data, "train", ft, 0, True, 0),
                  "cache": CachedWorldSplit(out / "train", ft, 0, True, 0)}
        torch.manual_seed(0)
        model = build_model(cfg).train()
        opt = torch.optim.AdamW(model.parameters(), lr=1e-4)

        # run by timed() within this iteration; the defaults bind this iteration's model and opt
        def train_step(b: dict, model: torch.nn.Module = model,
                       opt: torch.optim.Optimizer = opt) -> None:
            loss = (model(**{k: b[k] for k in INPUT_NAMES}) - b["future"]).abs().mean()
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()

        rows: dict[str, list[dict]] = {k: [] for k in
                                       ("today", "cache", "data_today", "data_cache")}
        for r in range(args.rounds):
            for kind, ds in splits.items():
                rows[kind].append(timed(args.steps, loader(ds, args.batch, args.workers, r),
                                        train_step))
                rows[f"data_{kind}"].append(timed(
                    args.steps, loader(ds, args.batch, args.workers, r), lambda b: None))
        fixed = next(iter(loader(splits["cache"], args.batch, 0, 0)))
        rows["model_only"] = [timed(args.steps, iter(lambda fixed=fixed: fixed, None), train_step)
                              for _ in range(args.rounds)]
        m = {k: summarize(v) for k, v in rows.items()}
        m["ratio_cache_vs_today"] = m["cache"]["samples_per_s"] / m["today"]["samples_per_s"]
        m["cpu_ratio_today_vs_cache"] = (m["today"]["cpu_ms_per_sample"]
                                         / m["cache"]["cpu_ms_per_sample"])
        m["meets_target"] = m["ratio_cache_vs_today"] >= TARGET_RATIO
        result["models"][name] = m
        print(f"{name}: " + ", ".join(
            f"{k} {v['samples_per_s']:.1f}/s {v['cpu_ms_per_sample']:.2f} ms"
            for k, v in m.items() if isinstance(v, dict))
            + f"; cache/today {m['ratio_cache_vs_today']:.2f}x", flush=True)
    result["loadavg_start"], result["loadavg_end"] = load_start, os.getloadavg()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=1))
    print(f"{'model':12s} {'row':12s} {'samples/s':>10s} {'CPU ms/sample':>14s}")
    for name, m in result["models"].items():
        for k, v in m.items():
            if isinstance(v, dict):
                print(f"{name:12s} {k:12s} {v['samples_per_s']:10.1f} "
                      f"{v['cpu_ms_per_sample']:14.2f}")
        print(f"{name:12s} {'cache/today':12s} {m['ratio_cache_vs_today']:10.2f}x (target "
              f">= {TARGET_RATIO}x: {'met' if m['meets_target'] else 'not met'})")
    print(f"load average {result['loadavg_start'][0]:.1f} -> {result['loadavg_end'][0]:.1f} "
          f"on {result['cpus']} CPUs; wrote {args.out}")


if __name__ == "__main__":
    main()
