"""The junction benchmark: navigation following where the navigation decides something, with
cluster-bootstrap intervals (sng.eval.bootstrap) and navigation responsiveness
(sng.eval.responsiveness), for single planners, several training seeds of one recipe, and paired
differences between planners.

Samples: every sample of the given datasets' splits (maps the planners never saw: the caller's
choice of data) at which the expert itself reaches past a branching maneuver within its 4 s
(sng.eval.navigation: turn, keep left/right, U-turn, roundabout entry, straight through a
junction): there the plan has to pick a branch. Each planner's plan is scored on all of them:
wrong-branch rate over the plans that reach the branch (`branches_decided`), success (corridor +
right branch) overall and by maneuver type, route adherence, L2 against the expert, and the
responsiveness variants (for planners that take navigation edits; None otherwise).
"""

from __future__ import annotations

import glob
import hashlib
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import sng
from sng.eval.bootstrap import ClusterBootstrap
from sng.eval.counterfactual import FACTUAL, navigation_planner
from sng.eval.navigation import NavigationConfig, NavigationResult, navigation_following
from sng.eval.openloop import l2_errors
from sng.eval.planners import Observation, Planner, check_plan
from sng.eval.responsiveness import (
    VARIANT_NAMES,
    VARIANTS,
    NavigationReference,
    ResponsivenessConfig,
    navigation_reference,
    sample_responsiveness,
)
from sng.eval.scene import Scene
from sng.sample import Sample
from sng.world.dataset import SampleDataset

CLUSTER_KINDS = ("scene", "map")
SPLITS = ("train", "val", "test")


@dataclass
class JunctionConfig:
    splits: tuple[str, ...] = SPLITS   # dataset splits scanned (all unseen by the planners)
    cluster_by: str = "scene"          # bootstrap unit: "scene" (one drive) or "map"
    resamples: int = 2000              # [-] bootstrap replicates
    confidence: float = 0.95           # [-] interval
    seed: int = 0                      # [-] bootstrap generator seed
    limit: int | None = None           # at most this many junction samples, spread evenly
    navigation: NavigationConfig = field(default_factory=NavigationConfig)
    responsiveness: ResponsivenessConfig = field(default_factory=ResponsivenessConfig)

    def __post_init__(self) -> None:
        if self.cluster_by not in CLUSTER_KINDS:
            raise ValueError(f"cluster_by: unknown {self.cluster_by!r}; known: {CLUSTER_KINDS}")
        bad = set(self.splits) - set(SPLITS)
        if bad or not self.splits:
            raise ValueError(f"splits: {sorted(bad) or 'empty'} not in {SPLITS}")
        if self.limit is not None and self.limit < 1:
            raise ValueError(f"limit must be >= 1, got {self.limit}")


@dataclass
class JunctionSample:
    sample: Sample
    scene: Scene
    source: str                        # "<root>:<split>:<index>"
    expert: NavigationResult           # the expert's own navigation result (decided)
    reference: NavigationReference     # what the navigation asks for (responsiveness)

    def cluster(self, kind: str) -> str:
        return self.sample.map_name if kind == "map" else self.sample.scene_id


def select_junction_samples(roots: list[Path], cfg: JunctionConfig,
                            log: Callable[[str], None] = print) -> tuple[list[JunctionSample],
                                                                         dict]:
    """The samples where the expert decides a branch, and scan counts per dataset."""
    picked: list[JunctionSample] = []
    scanned = {}
    for root in roots:
        for split in cfg.splits:
            ds = SampleDataset(root, split)
            n_before = len(picked)
            for i in range(len(ds)):
                sample = ds[i]
                scene = Scene.from_sample(sample)
                expert = navigation_following(scene, sample.future, cfg.navigation)
                if expert.branch_decided:
                    picked.append(JunctionSample(sample, scene, f"{root}:{split}:{i}", expert,
                                                 navigation_reference(scene)))
            scanned[f"{root}:{split}"] = {"samples": len(ds), "junction": len(picked) - n_before}
            log(f"[junctions] {root} {split}: {len(picked) - n_before} of {len(ds)} samples")
    if cfg.limit is not None and len(picked) > cfg.limit:
        keep = np.linspace(0, len(picked) - 1, cfg.limit).round().astype(int)
        picked = [picked[i] for i in keep]
    if not picked:
        raise ValueError(f"no junction samples in {[str(r) for r in roots]} {cfg.splits}")
    return picked, scanned


def score_planner(planner: Planner, samples: list[JunctionSample],
                  cfg: JunctionConfig) -> list[dict]:
    """One row per sample: navigation, L2 and (when the planner takes edits) responsiveness."""
    privileged = bool(getattr(planner, "privileged", False))
    nav_planner = navigation_planner(planner)
    rows = []
    for js in samples:
        obs = Observation.from_scene(js.scene, js.sample, privileged)
        plan = check_plan(planner.plan(obs), planner.name)
        nav = navigation_following(js.scene, plan, cfg.navigation)
        err = l2_errors(plan[None], js.sample.future[None])[0]
        row = {"source": js.source, "scene_id": js.sample.scene_id, "map": js.sample.map_name,
               "t": js.sample.t, "maneuver": js.expert.maneuver, "decided": nav.branch_decided,
               "wrong": nav.wrong_branch, "success": nav.success, "adherence": nav.adherence,
               "l2_mean": float(err.mean()), "l2_4s": float(err[-1]),
               "lateral_4s_m": float(plan[-1, 1]), "responsiveness": None}
        if nav_planner is not None:
            row["responsiveness"] = sample_responsiveness(
                nav_planner, obs, js.reference, cfg.responsiveness, plans={FACTUAL: plan})
        rows.append(row)
    return rows


def metric_parts(rows: list[dict], maneuvers: list[str]) -> dict[str, tuple[np.ndarray,
                                                                            np.ndarray]]:
    """metric -> (num, den) over the samples: each statistic is sum(num) / sum(den)."""
    one = np.ones(len(rows))

    def col(key: str) -> np.ndarray:
        return np.array([float(r[key]) for r in rows])

    decided = col("decided")
    out = {"wrong_branch_rate": (col("wrong") * decided, decided),
           "decided_share": (decided, one),
           "success_rate": (col("success"), one),
           "route_adherence": (col("adherence"), one),
           "l2_mean": (col("l2_mean"), one), "l2_4s": (col("l2_4s"), one),
           "abs_lateral_4s_m": (np.abs(col("lateral_4s_m")), one)}
    for m in maneuvers:
        is_m = np.array([r["maneuver"] == m for r in rows], float)
        out[f"success/{m}"] = (col("success") * is_m, is_m)
    if rows and rows[0]["responsiveness"] is not None:
        for v in VARIANT_NAMES:
            el = np.array([r["responsiveness"][v]["eligible"] for r in rows], float)
            fol = np.array([r["responsiveness"][v]["follows"] for r in rows], float)
            gain = np.array([r["responsiveness"][v]["gain"] for r in rows], float)
            out[f"responsiveness/{v}/follows"] = (fol * el, el)
            out[f"responsiveness/{v}/gain"] = (gain * el, el)
    return out


@dataclass
class PlannerGroup:
    """One planner, or several model files of one recipe (training seeds)."""
    name: str
    planners: list[Planner]
    files: list[str] = field(default_factory=list)


def parse_groups(spec: str, make: Callable[[str], Planner]) -> list[PlannerGroup]:
    """Comma list of [LABEL=]PLANNER; a model entry model:A.pt+B.pt+C.pt (or model:GLOB
    matching several files) is one recipe with several training seeds."""
    groups = []
    for entry in [e.strip() for e in spec.split(",") if e.strip()]:
        label, _, body = entry.rpartition("=") if "=" in entry else ("", "", entry)
        files: list[str] = []
        if body.startswith("model:"):
            for part in body[len("model:"):].split("+"):
                found = sorted(glob.glob(part)) if any(c in part for c in "*?[") else [part]
                if not found:
                    raise ValueError(f"--planners: {part!r} matches no model file")
                files.extend(found)
            planners = [make(f"model:{f}") for f in files]
        else:
            planners = [make(body)]
        names = {p.name for p in planners}
        name = label or (names.pop() if len(names) == 1 else body)
        groups.append(PlannerGroup(name, planners, files))
    if not groups:
        raise ValueError("--planners: empty list")
    if len({g.name for g in groups}) != len(groups):
        raise ValueError(f"--planners: two entries named alike {[g.name for g in groups]}; "
                         "give them labels (LABEL=PLANNER)")
    return groups


def git_commit() -> str:
    try:
        head = subprocess.run(["git", "-C", str(sng.REPO_ROOT), "rev-parse", "HEAD"],
                              capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(sng.REPO_ROOT), "status", "--porcelain",
                                "--untracked-files=no"], capture_output=True, text=True,
                               check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("-dirty" if dirty else "")


def manifest_hash(root: Path) -> str:
    """sha256 of a dataset's manifest.json (it lists every shard with its sha256)."""
    return "sha256:" + hashlib.sha256((Path(root) / "manifest.json").read_bytes()).hexdigest()


def model_metadata(planner: Planner) -> dict | None:
    meta = getattr(planner, "metadata", None)
    if not meta:
        return None
    return {k: meta.get(k) for k in ("name", "training_data_hash", "training_step",
                                     "navigation", "command_override")}


def run_benchmark(roots: list[Path], groups: list[PlannerGroup], cfg: JunctionConfig,
                  compare: list[tuple[str, str]] | None = None,
                  log: Callable[[str], None] = print) -> tuple[dict, dict]:
    """(report, per-sample rows by planner file). The report holds, per group, every metric
    with its value, interval, n and cluster count; per comparison, paired differences."""
    compare = compare or []
    names = {g.name for g in groups}
    for a, b in compare:
        for x in (a, b):
            if x not in names:
                raise ValueError(f"--compare: no planner named {x!r}; known: {sorted(names)}")
    commit = git_commit()          # the code that measures, before anything else changes
    samples, scanned = select_junction_samples(roots, cfg, log)
    boot = ClusterBootstrap(np.array([s.cluster(cfg.cluster_by) for s in samples]),
                            cfg.resamples, cfg.confidence, cfg.seed)
    maneuvers = sorted({s.expert.maneuver for s in samples})
    parts: dict[str, list[dict]] = {}
    rows_by_file: dict[str, list[dict]] = {}
    report_groups = {}
    for g in groups:
        per_file, decided = [], []
        for i, planner in enumerate(g.planners):
            t0 = time.perf_counter()
            rows = score_planner(planner, samples, cfg)
            key = g.name if len(g.planners) == 1 else f"{g.name}#{i}"
            rows_by_file[key] = rows
            per_file.append(metric_parts(rows, maneuvers))
            decided.append(int(sum(r["decided"] for r in rows)))
            log(f"[junctions] {key}: {len(rows)} samples in {time.perf_counter() - t0:.0f} s")
        parts[g.name] = per_file
        report_groups[g.name] = {
            "files": g.files, "seeds": len(g.planners),
            "models": [model_metadata(p) for p in g.planners], "branches_decided": decided,
            "metrics": {m: boot.estimate([pf[m] for pf in per_file]) for m in per_file[0]}}
    comparisons = []
    for a, b in compare:
        shared = [m for m in parts[a][0] if m in parts[b][0]]
        comparisons.append({"a": a, "b": b, "metrics": {
            m: boot.difference([pf[m] for pf in parts[a]], [pf[m] for pf in parts[b]])
            for m in shared}})
    report = {
        "benchmark": {
            "data": [str(r) for r in roots],
            "data_hash": {str(r): manifest_hash(r) for r in roots},
            "splits": list(cfg.splits), "scanned": scanned,
            "junction_samples": len(samples), "clusters": boot.num_clusters,
            "cluster_by": cfg.cluster_by, "resamples": cfg.resamples,
            "confidence": cfg.confidence, "bootstrap_seed": cfg.seed,
            "maneuvers": {m: sum(s.expert.maneuver == m for s in samples) for m in maneuvers},
            "responsiveness_eligible": {
                v.name: int(sum(s.reference.eligible(v, cfg.responsiveness) for s in samples))
                for v in VARIANTS},
            "commit": commit, "command": " ".join(["sng-eval"] + sys.argv[1:]),
            "order": [g.name for g in groups],
        },
        "planners": report_groups, "comparisons": comparisons}
    return report, rows_by_file


# ---- markdown ----------------------------------------------------------------------------------

def fmt(m: dict | None, scale: float = 1.0, digits: int = 2, with_n: bool = False) -> str:
    """'value [lo, hi]' (and ' (n)'), '-' when undefined."""
    if m is None or m.get("value") is None or not np.isfinite(m["value"]):
        return "-"
    lo, hi = m["ci"]
    ci = (f" [{lo * scale:.{digits}f}, {hi * scale:.{digits}f}]"
          if lo is not None and np.isfinite(lo) else "")
    n = f" ({int(m['n'])})" if with_n else ""
    return f"{m['value'] * scale:.{digits}f}{ci}{n}"


def _groups(report: dict) -> list[tuple[str, dict]]:
    """Planners in the order given on the command line (JSON sorts its keys)."""
    order = report["benchmark"].get("order") or list(report["planners"])
    return [(n, report["planners"][n]) for n in order]


def navigation_table(report: dict) -> str:
    """Markdown: wrong branch (n decided), success overall and per maneuver, adherence, L2."""
    b = report["benchmark"]
    mans = list(b["maneuvers"])
    head = (["planner", "wrong branch (n decided)", "success"]
            + [f"{m} ({b['maneuvers'][m]})" for m in mans]
            + ["route adh.", "L2 mean [m]", "L2 4 s [m]", "abs y 4 s [m]"])
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for name, g in _groups(report):
        m = g["metrics"]
        cells = [name + (f" ({g['seeds']} seeds)" if g["seeds"] > 1 else ""),
                 fmt(m["wrong_branch_rate"], with_n=True), fmt(m["success_rate"])]
        cells += [fmt(m.get(f"success/{x}")) for x in mans]
        cells += [fmt(m["route_adherence"]), fmt(m["l2_mean"]), fmt(m["l2_4s"]),
                  fmt(m["abs_lateral_4s_m"])]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def responsiveness_table(report: dict) -> str:
    """Markdown: follows / gain per variant (n eligible samples in the header)."""
    el = report["benchmark"].get("responsiveness_eligible", {})
    head = ["planner"] + [f"{v} (n={el.get(v, 0)})" for v in VARIANT_NAMES]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for name, g in _groups(report):
        m = g["metrics"]
        if "responsiveness/mirror/follows" not in m:
            lines.append(f"| {name} | " + " | ".join("n/a" for _ in VARIANT_NAMES) + " |")
            continue
        cells = [f"{fmt(m[f'responsiveness/{v}/follows'])} / {fmt(m[f'responsiveness/{v}/gain'])}"
                 for v in VARIANT_NAMES]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def comparison_table(report: dict) -> str:
    """Markdown: paired differences a - b with intervals ('' when there are none)."""
    if not report["comparisons"]:
        return ""
    keys = [("wrong_branch_rate", "wrong branch"), ("success_rate", "success"),
            ("l2_mean", "L2 mean [m]"), ("responsiveness/mirror/follows", "mirror follows"),
            ("responsiveness/mirror/gain", "mirror gain")]
    lines = ["| a - b | " + " | ".join(h for _, h in keys) + " |", "|---|" + "---|" * len(keys)]
    for c in report["comparisons"]:
        cells = []
        for key, _ in keys:
            x = c["metrics"].get(key)
            if x is None or x["difference"] is None or not np.isfinite(x["difference"]):
                cells.append("-")
                continue
            lo, hi = x["ci"]
            ci = (f" [{lo:+.3f}, {hi:+.3f}]" if lo is not None and np.isfinite(lo) else "")
            cells.append(f"{x['difference']:+.3f}{ci}" + (" *" if x["excludes_zero"] else ""))
        lines.append(f"| {c['a']} - {c['b']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n\n`*`: the interval excludes 0.\n"


def summary_line(report: dict) -> str:
    b = report["benchmark"]
    pct = round(100 * b["confidence"])
    return (f"{b['junction_samples']} junction samples (the expert decides a branch) in "
            f"{b['clusters']} {b['cluster_by']} clusters; data {', '.join(b['data'])} "
            f"({', '.join(b['splits'])}; {', '.join(h[:19] for h in b['data_hash'].values())}); "
            f"commit {b['commit'][:12]}{'-dirty' if b['commit'].endswith('-dirty') else ''}. "
            f"Values with {pct} % cluster-bootstrap intervals "
            f"(by {b['cluster_by']}, {b['resamples']} resamples); several files of one recipe: "
            "the mean over seeds, its interval over the samples (seed spread in the JSON).")


def markdown(report: dict) -> str:
    parts = ["# Junction benchmark\n", summary_line(report) + "\n", "## Navigation\n",
             navigation_table(report), "## Responsiveness (follows / gain)\n",
             responsiveness_table(report)]
    if report["comparisons"]:
        parts += ["## Paired differences (a - b)\n", comparison_table(report)]
    return "\n".join(parts)
