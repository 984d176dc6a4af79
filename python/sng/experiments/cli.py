"""``python reproduce.py`` (from python/; ``sng-reproduce`` once installed): the paper's tables.

    python reproduce.py --table command|sng|main|closed_loop|all [--budget smoke|full]
                        [--seeds N] [--jobs 2] [--work DIR] [--results DIR] [--docs FILE]
                        [--data DIR] [--test-data DIR] [--bench-data DIR ...]
    python reproduce.py --render            # docs/tables.md from results/*.json

Trains every run the table needs that is not done (continuing stopped ones), exports, evaluates
the exported files and writes ``<results>/<table>.json``, ``.md`` and ``.png``, then renders the
docs page. ``--budget smoke`` makes a tiny dataset, trains a few steps and evaluates a handful of
samples and routes (minutes; its outputs default to ``<work>/smoke/``, never the committed
``results/``) and exits 1 when a cell is not a number. Details: sng/experiments/README.md.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import sng
from sng.experiments import specs, tables
from sng.experiments.measure import Benchmarks

SMOKE_DATA = {"scenes": 8, "seed": 7, "scenes_per_map": 2, "max_duration_s": 20.0,
              "vehicles": 20, "kinds": ("grid", "roundabout"), "workers": 1}


def smoke_data(work: Path, log=print) -> Path:
    """The smoke budget's dataset (8 scenes of 20 s on 4 grid / roundabout maps: train, val,
    test), made once per work dir (~10 s on an idle core)."""
    from sng.experiments.ids import sha256_json
    from sng.world.generate import GenerateConfig, generate

    cfg = GenerateConfig(**SMOKE_DATA)
    out = work / "data" / f"smoke-{sha256_json(cfg.identity())[:12]}"
    if not (out / "manifest.json").is_file():
        t0 = time.perf_counter()
        generate(out, cfg, progress=False)
        log(f"[data] smoke dataset {out} in {time.perf_counter() - t0:.0f} s")
    return out


def parse(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="reproduce.py", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--table", choices=(*specs.TABLES, "all"),
                   help="the table to produce (all: the four in order, runs shared)")
    p.add_argument("--render", action="store_true",
                   help="only render the docs page from the results folder's <table>.json")
    p.add_argument("--budget", choices=specs.BUDGETS, default="full",
                   help="smoke: tiny generated data, 2 training steps a run, a handful of "
                        "samples and routes (CI, minutes); full: the committed tables "
                        "(hours of training; default)")
    p.add_argument("--seeds", type=int, default=None, metavar="N",
                   help="training seeds per learned row (default: full 3 for command and "
                        "sng, 1 for main and closed_loop; smoke 2 for command, 1 otherwise)")
    p.add_argument("--jobs", type=int, default=1, metavar="N",
                   help="training runs at once (default 1: in this process; more: one "
                        "subprocess each, one torch thread each)")
    p.add_argument("--work", default="runs/reproduce", metavar="DIR",
                   help="runs, exports, evaluation rows, token caches (relative: to the "
                        "repository root; default runs/reproduce)")
    p.add_argument("--results", default=None, metavar="DIR",
                   help="table JSON / markdown / plot folder (default results/; smoke: "
                        "<work>/smoke/results)")
    p.add_argument("--docs", default=None, metavar="FILE",
                   help="docs page (default docs/tables.md; smoke: <work>/smoke/tables.md)")
    p.add_argument("--data", default=None, metavar="DIR",
                   help="training dataset for every learned run (default: each config's "
                        "data.root; smoke: a generated tiny set)")
    p.add_argument("--test-data", default=None, metavar="DIR",
                   help="open-loop dataset, its test split (default: the training data)")
    p.add_argument("--bench-data", nargs="+", default=None, metavar="DIR",
                   help="junction benchmark datasets (default data/junction-bench)")
    args = p.parse_args(argv)
    if not args.render and not args.table:
        p.error("give --table (or --render)")
    if args.seeds is not None and args.seeds < 1:
        p.error(f"--seeds must be >= 1, got {args.seeds}")
    if args.jobs < 1:
        p.error(f"--jobs must be >= 1, got {args.jobs}")
    return args


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    work = sng.repo_path(args.work)
    smoke = args.budget == "smoke"
    results = sng.repo_path(args.results) if args.results else (
        work / "smoke" / "results" if smoke else sng.REPO_ROOT / "results")
    docs = sng.repo_path(args.docs) if args.docs else (
        work / "smoke" / "tables.md" if smoke else sng.REPO_ROOT / "docs" / "tables.md")
    if args.render:
        tables.render_docs(results, docs)
        return 0
    import torch

    torch.set_num_threads(1)
    budget = specs.budget(args.budget)
    data = sng.repo_path(args.data) if args.data else (smoke_data(work, log) if smoke else None)
    data_overrides = [f"data.root={data}"] if data else []
    if data is None:
        from sng.training.config import load_config

        data = sng.repo_path(load_config(specs.PYTHON_DIR / specs.ENCODER.config)
                             ["data"]["root"])
    test = sng.repo_path(args.test_data) if args.test_data else data
    bench = ([sng.repo_path(b) for b in args.bench_data] if args.bench_data else
             [data] if smoke else [sng.repo_path("data/junction-bench")])
    ctx = tables.Context(work, budget, Benchmarks(
        work, test, bench, budget.openloop_limit, budget.junction_limit, budget.suite,
        budget.routes, log=log), data_overrides, args.jobs, log)
    names = specs.TABLES if args.table == "all" else (args.table,)
    command = ["python", "reproduce.py", *(sys.argv[1:] if argv is None else argv)]
    status = 0
    for name in names:
        try:
            table = tables.run_table(name, args.seeds, ctx, command)
        except ValueError as e:
            print(f"reproduce.py: {e}", file=sys.stderr)
            return 2
        paths = tables.write(table, results)
        log(f"[{name}] " + ", ".join(str(p) for p in paths))
        problems = tables.check_cells(table)
        for problem in problems:
            log(f"[{name}] cell check: {problem}")
        status = status or (1 if problems else 0)
    tables.render_docs(results, docs)
    return status


if __name__ == "__main__":
    sys.exit(main())
