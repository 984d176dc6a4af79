"""``sng-train`` / ``python train.py`` (run from python/):

    sng-train --config configs/X.yaml [--resume auto|PATH] key.sub=value ...   train
    sng-train cache --config configs/X.yaml [--data DIR] [--splits ...]       build the cache

A run stopped by SIGTERM writes its checkpoint and exits with 143; ``--resume auto`` continues it.
Each subcommand imports its implementation when it runs (torch, SUMO and the world take
seconds to import), so ``--help`` answers at once; those are this module's only imports inside
functions.
"""

from __future__ import annotations

import argparse
import json
import sys

from sng.training.config import load_config

EXIT_SIGNAL = 128 + 15


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["cache"]:
        from sng.training.cache import main as cache_main
        return cache_main(argv[1:])
    parser = argparse.ArgumentParser(description="Train an SNG planner (SNG-VLA or a baseline).")
    parser.add_argument("--config", help="YAML config (defaults: sng/training/config.py)")
    parser.add_argument("--resume", help="checkpoint to resume, or 'auto' for <out_dir>/last.pt "
                        "when it exists (same as train.resume=...)")
    parser.add_argument("overrides", nargs="*", help="key.sub=value, e.g. train.epochs=3")
    args = parser.parse_args(argv)
    overrides = list(args.overrides) + ([f"train.resume={args.resume}"] if args.resume else [])
    cfg = load_config(args.config, overrides)
    from sng.training.trainer import train
    result = train(cfg)
    if result["val"]:
        print(json.dumps(result, indent=2))
    return EXIT_SIGNAL if result["stop_reason"] == "signal" else 0


if __name__ == "__main__":
    raise SystemExit(main())
