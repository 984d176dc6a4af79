"""Train, export and evaluate one model in one command (run from python/):

    python ship.py --config configs/sng_vla_tiny.yaml

1. ``train.py --config CONFIG`` (checkpoints in runs/<name>/ at the repository root: last.pt,
   and best.pt, the epoch with the best validation ``train.stop_metric``),
2. ``export.py`` of best.pt (last.pt when no epoch completed) to ``models/<name>.pt``
   (parity-checked),
3. open-loop evaluation of the exported file on the val and test splits, written into
   ``models/<name>.json`` beside the file (the metadata plus ``evaluation``).
Extra ``key=value`` arguments go to the training config.
"""

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import sng  # noqa: E402
from sng.training.config import load_config  # noqa: E402
from sng.training.evaluate import evaluate_file  # noqa: E402
from sng.training.export import export  # noqa: E402
from sng.training.trainer import run_dir, train  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--config", required=True, help="training config YAML (configs/*.yaml)")
    p.add_argument("--models-dir", default=str(sng.REPO_ROOT / "models"),
                   help="where <name>.pt and <name>.json go (default: models/ of the repository)")
    p.add_argument("--skip-train", action="store_true",
                   help="export + evaluate the last run (no training)")
    p.add_argument("--checkpoint", choices=("best", "last"), default="best",
                   help="which checkpoint of the run to export (default best)")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE",
                   help="training config overrides, e.g. train.epochs=4")
    args = p.parse_args(argv)
    cfg = load_config(args.config, args.overrides)
    out_dir = run_dir(cfg["train"]["out_dir"])
    if not args.skip_train:
        train(cfg)
    ckpt = out_dir / f"{args.checkpoint}.pt"
    if not ckpt.is_file():
        ckpt = out_dir / "last.pt"
    name = cfg["model"].get("name", Path(args.config).stem)
    out = Path(args.models_dir) / f"{name}.pt"
    meta = export(ckpt, out, name)
    print(f"wrote {out} from {ckpt} (parity max abs diff {meta['parity_max_abs_diff']:.2e})",
          flush=True)
    evaluation = {}
    if cfg["data"]["kind"] == "sng":
        for split in ("val", "test"):
            evaluation[split] = evaluate_file(out, cfg["data"]["root"], split)
            print(f"[{split}] " + json.dumps(evaluation[split]), flush=True)
    meta["evaluation"] = evaluation
    meta["reproduce"] = f"cd python && python ship.py --config {args.config} " + " ".join(
        args.overrides)
    out.with_suffix(".json").write_text(json.dumps(meta, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
