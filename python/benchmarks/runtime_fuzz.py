"""Fuzz ``sng_planner --lcm``: hostile messages on every input channel, valid input at 10 Hz in
between (sng.runtime.fuzz has the categories).

    .venv/bin/python python/benchmarks/runtime_fuzz.py --messages 100000 --json runs/fuzz.json

Targets (issue 13): 0 crashes, 0 hangs (no silence of the node over 1 s), 0 non-finite numbers
published, a valid plan within 1 s of every burst of attacks, peak RSS at most 100 MB above the
idle RSS. The node's stderr goes to ``--stderr`` (it logs one line per kind of rejection). Prints
the report and writes it as JSON; exit code 1 when a target is missed. tests/test_runtime_fuzz.py
runs a small seeded version of this in CI.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import sng
from sng import bus
from sng.runtime import fuzz, path_follower


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--messages", type=int, default=100_000,
                    help="hostile messages sent in all (default %(default)s)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the attacks (default %(default)s)")
    ap.add_argument("--model", type=Path, default=None,
                    help="model file (default: models/sng_vla_tiny.pt, else the path follower)")
    ap.add_argument("--burst-max", type=int, default=100,
                    help="attacks per burst: 1..this (default 100)")
    ap.add_argument("--json", type=Path, default=None, help="write the report here")
    ap.add_argument("--stderr", type=Path, default=None,
                    help="the node's log (default: a temp file)")
    args = ap.parse_args()
    bus.ensure_multicast_route()
    url = bus.test_url(35000 + os.getpid() % 5000)
    tmp = Path(tempfile.mkdtemp())
    model = args.model
    if model is None:
        shipped = sng.REPO_ROOT / "models" / "sng_vla_tiny.pt"
        if shipped.exists():
            model = shipped
        else:
            model = tmp / "path_follower.pt"
            path_follower.save(model)
    stderr_path = args.stderr or tmp / "sng_planner.stderr"
    proc = fuzz.start_node(Path(model), url, stderr_path)
    t0 = time.monotonic()
    try:
        rep = fuzz.run(url, proc.pid, args.messages, seed=args.seed, burst=(1, args.burst_max))
    finally:
        rc = fuzz.stop_node(proc)
    rep.exit_code = rc
    with open(stderr_path) as f:
        rep.log_lines = sum(1 for _ in f)
    out = rep.as_dict()
    out.update(model=str(model), url=url, wall_s=round(time.monotonic() - t0, 1),
               failures=rep.failures())
    text = json.dumps(out, indent=2)
    print(text)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(text + "\n")
    return 1 if out["failures"] else 0


if __name__ == "__main__":
    sys.exit(main())
