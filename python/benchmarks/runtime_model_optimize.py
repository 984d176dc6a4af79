"""``sng_planner --benchmark`` with model_optimize on and off, at 1 and 2 threads, interleaved.

    .venv/bin/python python/benchmarks/runtime_model_optimize.py [--model FILE] [--rounds R]
                                                                 [--iterations N]

Each round runs every configuration once, in turn, so that a change of machine load hits all of
them alike; the table gives, per configuration, the median over rounds of the model and cycle
p50 and the worst p99 and max over rounds (the tails are what the default has to be chosen by).
"""

from __future__ import annotations

import argparse
import subprocess
import tempfile
from pathlib import Path

import numpy as np

import sng

CONFIGS = [(threads, optimize) for threads in (2, 1) for optimize in (True, False)]


def run_once(model: Path, threads: int, optimize: bool, iterations: int,
             folder: Path) -> dict[str, tuple[float, float, float]]:
    cfg = folder / f"t{threads}_{int(optimize)}.cfg"
    cfg.write_text(f"num_threads = {threads}\nmodel_optimize = {str(optimize).lower()}\n")
    out = subprocess.run([str(sng.build_dir() / "bin" / "sng_planner"), "--benchmark",
                          "--config", str(cfg), "--model", str(model), "--iterations",
                          str(iterations)], capture_output=True, text=True, check=True).stdout
    table = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 6 and parts[1].isdigit():
            table[parts[0]] = (float(parts[2]), float(parts[4]), float(parts[5]))  # p50 p99 max
    return table


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--model", type=Path, default=sng.REPO_ROOT / "models" / "sng_vla_tiny.pt",
                    help="TorchScript model (default: models/sng_vla_tiny.pt)")
    ap.add_argument("--rounds", type=int, default=3,
                    help="rounds, each running every configuration once (default %(default)s)")
    ap.add_argument("--iterations", type=int, default=300,
                    help="planner cycles per configuration and round (default %(default)s)")
    args = ap.parse_args()
    folder = Path(tempfile.mkdtemp())
    runs: dict[tuple[int, bool], list[dict]] = {c: [] for c in CONFIGS}
    for _ in range(args.rounds):
        for threads, optimize in CONFIGS:
            runs[(threads, optimize)].append(run_once(args.model, threads, optimize,
                                                      args.iterations, folder))
    print(f"model {args.model.name}, {args.rounds} rounds x {args.iterations} cycles, "
          "p50 = median over rounds, p99 / max = worst round")
    print(f"{'threads':>7} {'optimize':>8} {'model_p50':>10} {'model_p99':>10} {'model_max':>10} "
          f"{'cycle_p50':>10} {'cycle_p99':>10}")
    for (threads, optimize), tables in runs.items():
        m50 = np.median([t["model"][0] for t in tables])
        m99 = max(t["model"][1] for t in tables)
        mmax = max(t["model"][2] for t in tables)
        c50 = np.median([t["cycle"][0] for t in tables])
        c99 = max(t["cycle"][1] for t in tables)
        print(f"{threads:>7} {optimize!s:>8} {m50:>10.3f} {m99:>10.3f} {mmax:>10.3f} "
              f"{c50:>10.3f} {c99:>10.3f}")


if __name__ == "__main__":
    main()
