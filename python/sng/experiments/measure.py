"""Evaluation of exported files and reference planners, one row per sample or route, cached.

Three sources, each the project's own evaluation code (sng.eval), called per planner:

- ``openloop``: the PDM score (NAVSIM v1.1 rules, sng.eval.pdm) and L2 of every sample of the
  open-loop test split (``evaluate_open_loop``, EP against the PDM-Closed-style reference);
- ``junctions``: the junction benchmark's per-sample rows (``sng.eval.junctions.score_planner``:
  wrong branch, success, L2, navigation responsiveness per counterfactual variant);
- ``closed_loop``: per route of the closed-loop suite (``sng.eval.closed_loop.run_route``);
  learned planners drive through the C++ node (``sng.runtime.eval_planner.CppPlanner``).

A planner's rows are cached under ``<work>/eval/<source key>/<planner id>.json``; the source key
is the sha256 of the benchmark's identity (data manifest hashes, split, limit, routes) and of the
code that measures (CODE below), the planner id the exported file's sha256 or the reference
planner's name, so a rerun evaluates only what is new. Before each planner the torch generator
is seeded (EVAL_SEED): the ``random`` command override draws the same commands every time.
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import torch

import sng
from sng.eval.evaluate import evaluate_open_loop
from sng.eval.reference import ReferencePlanner
from sng.eval.report import _clean
from sng.experiments.ids import file_sha256, sha256_json
from sng.experiments.runs import manifest_hash
from sng.experiments.specs import SmokeRoute

# Imported where used: the dataset readers (sng.eval.data, sng.eval.junctions), the SUMO closed
# loop (sng.eval.closed_loop, sng.eval.cli) and the planners' files (sng.eval.model_planner,
# sng.runtime.eval_planner), about 2.5 s together: this module is on `reproduce.py --help`'s path.

EVAL_FORMAT = "sng-reproduce-eval-1"
EVAL_SEED = 0
# the code whose change changes a measurement (globs relative to the repository root)
SCORER_CODE = ("python/sng/eval/pdm.py", "python/sng/eval/metrics.py",
               "python/sng/eval/simulation.py", "python/sng/eval/reference.py",
               "python/sng/eval/config.py", "python/sng/eval/scene.py",
               "python/sng/eval/route.py", "python/sng/comfort.py", "python/sng/geometry.py",
               "python/sng/vehicle.py", "python/sng/enums.py", "cpp/pdm/*.h", "cpp/pdm/*.cc",
               "cpp/collision/*.h", "cpp/collision/*.cc")
CODE = {
    "openloop": (*SCORER_CODE, "python/sng/eval/evaluate.py", "python/sng/eval/data.py",
                 "python/sng/eval/openloop.py", "python/sng/eval/navigation.py",
                 "python/sng/eval/planners.py", "python/sng/eval/model_planner.py",
                 "python/sng/features.py", "cpp/features/*.h", "cpp/features/*.cc",
                 "cpp/sng/*.h", "cpp/sng/*.cc"),
    "junctions": ("python/sng/eval/junctions.py", "python/sng/eval/navigation.py",
                  "python/sng/eval/responsiveness.py", "python/sng/eval/counterfactual.py",
                  "python/sng/eval/path_oracle.py", "python/sng/eval/openloop.py",
                  "python/sng/eval/planners.py", "python/sng/eval/model_planner.py",
                  "python/sng/eval/scene.py", "python/sng/features.py", "cpp/features/*.h",
                  "cpp/features/*.cc", "cpp/sng/*.h", "cpp/sng/*.cc"),
    "closed_loop": (*SCORER_CODE, "python/sng/eval/closed_loop.py",
                    "python/sng/eval/replans.py", "python/sng/eval/planners.py",
                    "python/sng/world/*.py", "python/sng/runtime/*.py", "cpp/runtime/*.h",
                    "cpp/runtime/*.cc", "cpp/features/*.cc", "cpp/sng/*.cc"),
}


def code_fingerprint(globs: tuple[str, ...]) -> str:
    """sha256 over the named source files (path and content), sorted."""
    h = hashlib.sha256()
    for pattern in globs:
        for path in sorted(sng.REPO_ROOT.glob(pattern)):
            h.update(str(path.relative_to(sng.REPO_ROOT)).encode() + b"\0")
            h.update(path.read_bytes())
    return h.hexdigest()


def scorer_version() -> dict:
    """What the tables say scored them: the rules and a fingerprint of the scorer's code."""
    return {"rules": "NAVSIM v1.1 PDM score (sng.eval.pdm; eval README, 'PDM score')",
            "code_sha256": code_fingerprint(SCORER_CODE)[:16]}


@dataclass
class Benchmarks:
    """The data and routes the tables are measured on, and where rows are cached."""
    work: Path
    test_root: Path                        # open loop: this dataset's test split
    bench_roots: list[Path]                # junction benchmark datasets (unseen maps)
    openloop_limit: int | None = None
    junction_limit: int | None = None
    suite: str = "default"
    routes: tuple[SmokeRoute, ...] = ()    # instead of the whole suite: these, cut short
    test_split: str = "test"
    log: Callable[[str], None] = print
    _scenes: tuple | None = field(default=None, repr=False)
    _junction: tuple | None = field(default=None, repr=False)
    _reference: object = field(default=None, repr=False)

    def identity(self, source: str) -> dict:
        base = {"format": EVAL_FORMAT, "source": source,
                "code": code_fingerprint(CODE[source])}
        if source == "openloop":
            return {**base, "data": manifest_hash(self.test_root), "split": self.test_split,
                    "limit": self.openloop_limit}
        if source == "junctions":
            return {**base, "data": [manifest_hash(r) for r in self.bench_roots],
                    "limit": self.junction_limit}
        return {**base, "routes": [vars(s) for s in self.route_specs()]}

    def data(self) -> dict:
        """What the tables state about their data."""
        return {"openloop": {"root": str(self.test_root), "split": self.test_split,
                             "hash": manifest_hash(self.test_root),
                             "limit": self.openloop_limit},
                "junctions": {"roots": [str(r) for r in self.bench_roots],
                              "hash": [manifest_hash(r) for r in self.bench_roots],
                              "limit": self.junction_limit},
                "closed_loop": {"suite": self.suite if not self.routes else "smoke routes",
                                "routes": [s.name for s in self.route_specs()]}}

    # -- the samples, loaded once per process ----------------------------------------------------

    def scenes(self) -> tuple[list, list]:
        if self._scenes is None:
            from sng.eval.data import load_scenes

            t0 = time.perf_counter()
            self._scenes = load_scenes(self.test_root, self.test_split, self.openloop_limit)
            self.log(f"[eval] open loop: {len(self._scenes[0])} samples of {self.test_root} "
                     f"{self.test_split} in {time.perf_counter() - t0:.0f} s")
        return self._scenes

    def reference(self):
        if self._reference is None:
            self._reference = ReferencePlanner()     # caches its plan per scene
        return self._reference

    def junction_samples(self) -> tuple[list, object]:
        if self._junction is None:
            from sng.eval.junctions import JunctionConfig, select_junction_samples

            cfg = JunctionConfig(limit=self.junction_limit)
            samples, _ = select_junction_samples(self.bench_roots, cfg, self.log)
            self._junction = (samples, cfg)
        return self._junction

    def route_specs(self) -> list:
        from sng.eval.closed_loop import SUITES, suite_specs

        if not self.routes:
            return suite_specs(self.suite)
        by_name = {s.name: s for s in SUITES["default"]}
        missing = [r.name for r in self.routes if r.name not in by_name]
        if missing:
            raise ValueError(f"routes {missing}: not in the default suite")
        return [replace(by_name[r.name], max_duration_s=r.max_duration_s) for r in self.routes]


# ---- planners ------------------------------------------------------------------------------------

def planner_id(planner: str | Path) -> str:
    """A model file's content hash, or a reference planner's name."""
    if isinstance(planner, Path):
        return "file-" + file_sha256(planner)[:16]
    return planner


def _make(planner: str | Path, source: str, label: str):
    if isinstance(planner, Path):
        if source == "closed_loop":
            from sng.runtime.eval_planner import CppPlanner

            p = CppPlanner(model=planner)
            p.name = label
            return p
        from sng.eval.model_planner import TorchScriptPlanner

        return TorchScriptPlanner(planner)
    if source == "closed_loop" and planner == "expert_replay":
        from sng.eval.closed_loop import WorldExpert

        return WorldExpert()
    from sng.eval.cli import make_planners

    return make_planners(planner)[0]


def _close(p) -> None:
    if hasattr(p, "close"):
        p.close()


# ---- rows ----------------------------------------------------------------------------------------

def _openloop_rows(p, bench: Benchmarks) -> list[dict]:
    scenes, samples = bench.scenes()
    report = evaluate_open_loop(scenes, [p], samples, bench.reference())[0]
    keys = ("pdms", "nc", "dac", "ttc", "c", "ep", "l2_avg")
    return [{"cluster": s.scene_id, "sample": row["scene_id"],
             **{k: float(row[k]) for k in keys if k in row}}
            for s, row in zip(samples, report.per_scene)]


def _junction_rows(p, bench: Benchmarks) -> list[dict]:
    from sng.eval.junctions import score_planner

    samples, cfg = bench.junction_samples()
    rows = score_planner(p, samples, cfg)
    for js, row in zip(samples, rows):
        row["cluster"] = js.cluster(cfg.cluster_by)
    return rows


def _closed_loop_rows(p, bench: Benchmarks) -> list[dict]:
    from sng.eval.closed_loop import run_route

    rows = []
    for spec in bench.route_specs():
        r = run_route(spec, p, bench.work / "maps").as_dict()
        r.pop("trajectory", None)
        r["cluster"] = spec.name
        rows.append(r)
    if getattr(p, "invalid", 0):
        bench.log(f"[eval] {p.name}: {p.invalid} invalid trajectories from the C++ node")
    return rows


ROWS = {"openloop": _openloop_rows, "junctions": _junction_rows,
        "closed_loop": _closed_loop_rows}


def rows(planner: str | Path, source: str, bench: Benchmarks, label: str = "") -> list[dict]:
    """The planner's rows on ``source`` (cached)."""
    if source not in ROWS:
        raise ValueError(f"source {source!r}: not one of {sorted(ROWS)}")
    key = sha256_json(bench.identity(source))[:16]
    path = bench.work / "eval" / f"{source}-{key}" / f"{planner_id(planner)}.json"
    if path.is_file():
        return json.loads(path.read_text())["rows"]
    t0 = time.perf_counter()
    p = _make(planner, source, label or str(planner))
    try:
        torch.manual_seed(EVAL_SEED)
        out = ROWS[source](p, bench)
    finally:
        _close(p)
    wall = time.perf_counter() - t0
    bench.log(f"[eval] {source}: {label or planner} {len(out)} rows in {wall:.0f} s")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(_clean({"planner": str(planner), "label": label, "wall_s": wall,
                                      "identity": bench.identity(source), "rows": out})))
    tmp.replace(path)
    return out


# ---- rows -> (num, den) per statistic ----------------------------------------------------------

def openloop_parts(rs: list[dict]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    one = np.ones(len(rs))
    return {k: (np.array([r[k] for r in rs], float), one)
            for k in ("pdms", "nc", "dac", "ttc", "c", "ep", "l2_avg") if rs and k in rs[0]}


def junction_parts(rs: list[dict], maneuvers: list[str]) -> dict:
    from sng.eval.junctions import metric_parts

    return metric_parts(rs, maneuvers)


def closed_loop_parts(rs: list[dict], families: tuple[str, ...]) -> dict:
    def col(f):
        return np.array([f(r) for r in rs], float)

    one = np.ones(len(rs))
    out = {"driving_score": (col(lambda r: r["driving_score"]), one),
           "success_rate": (col(lambda r: r["success"]), one),
           "route_completion": (col(lambda r: r["completion"]), one),
           "efficiency": (col(lambda r: r["efficiency"] or 0.0),
                          col(lambda r: r["efficiency"] is not None)),
           "comfortness": (col(lambda r: r["comfortness"] or 0.0),
                           col(lambda r: r["comfortness"] is not None))}
    for fam in families:
        is_f = col(lambda r, f=fam: f in r["families"])
        out[f"multi_ability/{fam}"] = (col(lambda r: r["success"]) * is_f, is_f)
    return out
