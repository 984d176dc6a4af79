"""Speed of ``sng-qa generate`` with the grounded annotator (issue 16 target: >= 100,000 validated
pairs in <= 15 min on the project machine). Generates into a fresh folder (``--out``, removed
first), reports validated pairs, wall time, pairs per minute, the load average, writes JSON.

    PYTHONPATH=python .venv/bin/python python/benchmarks/qa_generate.py \\
        --data /work/data/base200 --out /work/data/qa-bench [--workers 1] \\
        [--json runs/qa_generate.json]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import time
from pathlib import Path

from sng.qa.generate import generate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", required=True, help="world dataset folder (with manifest.json)")
    ap.add_argument("--out", required=True, help="scratch QA folder (deleted first)")
    ap.add_argument("--workers", type=int, default=1,
                    help="generator processes (default %(default)s)")
    ap.add_argument("--json", default="runs/qa_generate.json",
                    help="JSON of the numbers (default %(default)s)")
    a = ap.parse_args()
    out = Path(a.out)
    if out.exists():
        shutil.rmtree(out)
    load0 = os.getloadavg()
    t0 = time.time()
    m = generate(a.data, out, workers=a.workers, progress=False)
    wall = time.time() - t0
    t = m["totals"]
    res = {"data": a.data, "workers": a.workers, "samples": t["samples"], "pairs": t["pairs"],
           "validated_pairs": t["kept"], "rejected_by_step": t["rejected_by_step"],
           "wall_s": wall, "validated_pairs_per_min": 60.0 * t["kept"] / wall,
           "load_average_start": load0, "load_average_end": os.getloadavg(),
           "cpus": os.cpu_count(), "target": {"validated_pairs": 100_000, "wall_s": 900}}
    Path(a.json).parent.mkdir(parents=True, exist_ok=True)
    Path(a.json).write_text(json.dumps(res, indent=1))
    print(f"{t['kept']} validated pairs of {t['pairs']} ({t['samples']} samples) in {wall:.0f} s "
          f"= {res['validated_pairs_per_min']:.0f} pairs/min, {a.workers} worker(s), load "
          f"{load0[0]:.1f} -> {res['load_average_end'][0]:.1f}")
    print(f"[qa_generate] {a.json}")


if __name__ == "__main__":
    main()
