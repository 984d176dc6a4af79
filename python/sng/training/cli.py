"""``python train.py --config configs/X.yaml key.sub=value ...`` (run from python/)."""

from __future__ import annotations

import argparse
import json

from sng.training.config import load_config


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Train an SNG planner (SNG-VLA or a baseline).")
    parser.add_argument("--config", help="YAML config (defaults: sng/training/config.py)")
    parser.add_argument("--resume", help="checkpoint to resume (same as train.resume=...)")
    parser.add_argument("overrides", nargs="*", help="key.sub=value, e.g. train.epochs=3")
    args = parser.parse_args(argv)
    overrides = list(args.overrides) + ([f"train.resume={args.resume}"] if args.resume else [])
    cfg = load_config(args.config, overrides)
    from sng.training.trainer import train
    result = train(cfg)
    if result["val"]:
        print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
