"""Export a trained checkpoint to TorchScript with metadata inside (run from python/):

    python export.py --checkpoint runs/sng_vla_tiny/last.pt --out ../models/sng_vla_tiny.pt

``--set command_override=random`` (any ModelConfig field) changes the exported variant, e.g. for
the command ablation at evaluation."""

import argparse
import sys
from pathlib import Path

import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))

from sng.training.export import export  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoint", required=True,
                        help="training checkpoint (runs/<name>/best.pt or last.pt)")
    parser.add_argument("--out", required=True,
                        help="TorchScript file to write, models/<name>.pt (its .json beside it)")
    parser.add_argument("--name", help="model name in the metadata (default: config name)")
    parser.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                        help="override a ModelConfig field of the exported variant")
    args = parser.parse_args(argv)
    overrides = {}
    for item in args.set:
        if "=" not in item:
            parser.error(f"--set {item!r}: expected FIELD=VALUE")
        key, value = item.split("=", 1)
        overrides[key] = yaml.safe_load(value)
    meta = export(args.checkpoint, args.out, args.name, **overrides)
    print(f"wrote {args.out} ({Path(args.out).stat().st_size / 1e6:.1f} MB), parity max abs diff "
          f"{meta['parity_max_abs_diff']:.2e} (<= 1e-5 required)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
