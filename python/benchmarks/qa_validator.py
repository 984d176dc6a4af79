"""The SNG-QA validator on a seeded corrupted set (issue 16 target: >= 1,000 answers per category,
rejects >= 99 % per category, accepts >= 99 % of clean answers).

Clean answers: the grounded annotator's on the dataset's samples (every question type), visited
in a seeded random order. Corrupted: for each category of ``sng.qa.corrupt`` (wrong side, object
that is not there, wrong light colour, decision against the trajectory, wrong exit number), one
corruption of a clean answer of a random question type, until ``--per-category`` of each (the
corruptor skips answers that offer none). Prints a table, writes JSON.

    PYTHONPATH=python .venv/bin/python python/benchmarks/qa_validator.py \\
        --data /work/data/base200 --per-category 2000 --out runs/qa_validator.json
"""

from __future__ import annotations

import argparse
import json
import os
import random
import time
from collections import Counter
from pathlib import Path

from sng.qa.corrupt import CATEGORIES, corrupt
from sng.qa.facts import FactExtractor
from sng.qa.grounded import GroundedAnnotator
from sng.qa.validate import validate
from sng.world.dataset import load_manifest
from sng.world.shards import ShardReader


def run(data: Path, per_category: int, seed: int, max_samples: int) -> dict:
    manifest = load_manifest(data)
    readers = {s["path"]: ShardReader(data / s["path"]) for s in manifest["shards"]}
    keys = [(p, i) for p, r in readers.items() for i in range(len(r))]
    rng = random.Random(seed)
    rng.shuffle(keys)
    fx, ann = FactExtractor(), GroundedAnnotator(seed)
    clean = Counter()
    clean_rejects: list[dict] = []
    cats = {c: Counter() for c in CATEGORIES}
    misses: dict[str, list[dict]] = {c: [] for c in CATEGORIES}
    t0 = time.time()
    visited = 0
    for path, i in keys[:max_samples or None]:
        if all(cats[c]["n"] >= per_category for c in CATEGORIES):
            break
        visited += 1
        f = fx(readers[path][i])
        answers = ann.annotate(f"{path}:{i}", f)
        for qtype, _, a in answers:
            v = validate(a, qtype, f)
            clean["n"] += 1
            clean["accepted"] += v.ok
            if not v.ok and len(clean_rejects) < 10:
                clean_rejects.append({"id": f"{path}:{i}:{qtype}", "answer": a,
                                      "reasons": v.reasons})
        for cat in CATEGORIES:
            if cats[cat]["n"] >= per_category:
                continue
            order = list(range(len(answers)))
            rng.shuffle(order)
            for k in order:
                qtype, _, a = answers[k]
                bad = corrupt(cat, a, qtype, f, rng)
                if bad is None:
                    continue
                v = validate(bad, qtype, f)
                cats[cat]["n"] += 1
                cats[cat][f"type_{qtype}"] += 1
                if v.ok:
                    if len(misses[cat]) < 10:
                        misses[cat].append({"id": f"{path}:{i}:{qtype}", "clean": a,
                                            "corrupted": bad})
                else:
                    cats[cat]["rejected"] += 1
                    cats[cat][f"caught_by_{v.first_failed}"] += 1
                break
    wall = time.time() - t0
    return {
        "data": str(data), "seed": seed, "per_category_target": per_category,
        "samples_visited": visited, "wall_s": wall, "load_average": os.getloadavg(),
        "clean": {"answers": clean["n"], "accepted": clean["accepted"],
                  "acceptance": clean["accepted"] / max(clean["n"], 1),
                  "rejected_examples": clean_rejects},
        "categories": {c: {"answers": cats[c]["n"], "rejected": cats[c]["rejected"],
                           "rejection": cats[c]["rejected"] / max(cats[c]["n"], 1),
                           "by_type": {k[5:]: v for k, v in cats[c].items()
                                       if k.startswith("type_")},
                           "caught_by": {k[10:]: v for k, v in cats[c].items()
                                         if k.startswith("caught_by_")},
                           "missed_examples": misses[c]} for c in CATEGORIES},
        "targets": {"per_category_answers": 1000, "rejection": 0.99, "clean_acceptance": 0.99},
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", required=True, help="world dataset folder (with manifest.json)")
    ap.add_argument("--per-category", type=int, default=2000,
                    help="corrupted answers per category (default %(default)s)")
    ap.add_argument("--seed", type=int, default=0,
                    help="seed of order and corruptions (default %(default)s)")
    ap.add_argument("--max-samples", type=int, default=0,
                    help="samples visited at most; 0 = as many as needed (default 0)")
    ap.add_argument("--out", default="runs/qa_validator.json",
                    help="JSON of the numbers (default %(default)s)")
    a = ap.parse_args()
    res = run(Path(a.data), a.per_category, a.seed, a.max_samples)
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(res, indent=1))
    print(f"{res['samples_visited']} samples, {res['wall_s']:.0f} s, load "
          f"{res['load_average'][0]:.1f}")
    print(f"{'category':<24} {'answers':>8} {'rejected':>9} {'rate':>8}")
    for c, r in res["categories"].items():
        print(f"{c:<24} {r['answers']:>8} {r['rejected']:>9} {r['rejection']:>8.2%}")
    cl = res["clean"]
    print(f"{'clean (accepted)':<24} {cl['answers']:>8} {cl['accepted']:>9} "
          f"{cl['acceptance']:>8.2%}")
    print(f"[qa_validator] {a.out}")


if __name__ == "__main__":
    main()
