"""Train an SNG planner: ``python train.py --config configs/sng_vla_tiny.yaml [key=value ...]``.

Multi-GPU / multi-node: ``torchrun --nproc_per_node=N train.py --config ...`` (DDP)."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from sng.training.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
