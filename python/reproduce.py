"""Reproduce the paper's tables in this world (run from python/):

    python reproduce.py --table command|sng|main|closed_loop|all [--budget smoke|full] [--seeds 3]

Trains what is missing (resumable, keyed by config + data hash), exports, evaluates the exported
files and writes ``results/<table>.json`` / ``.md`` / ``.png`` and ``docs/tables.md``. Options and
reference: ``python reproduce.py --help`` and ``sng/experiments/README.md``."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from sng.experiments.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
