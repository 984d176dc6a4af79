"""A table end to end: its runs trained (or reused), exported, evaluated; cells with intervals,
paired differences, findings; ``results/<table>.json``, ``.md``, ``.png`` and the docs page."""

from __future__ import annotations

import datetime
import json
import math
import os
import shlex
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sng.experiments import measure, specs
from sng.experiments.runs import Run, export_file, make_run, start_training, train_in_process
from sng.experiments.specs import Budget, Row, TableSpec
from sng.experiments.stats import SeedClusterBootstrap

TABLE_FORMAT = "sng-reproduce-table-1"
SOURCES = {"command": ("openloop", "junctions"), "sng": ("openloop", "junctions"),
           "main": ("openloop", "junctions"), "closed_loop": ("closed_loop",)}
NA_NO_EDITS = "n/a: the planner takes no navigation input to edit"
# a ratio whose denominator is 0 for every seed (e.g. the wrong-branch rate of a planner whose
# plans decided no branch at any junction sample): undefined, not a number to average
NA_NO_DATA = "no data: the statistic's denominator is 0 (no sample it applies to)"
DECLARED_NA = (NA_NO_EDITS, NA_NO_DATA)


@dataclass
class Context:
    work: Path
    budget: Budget
    bench: measure.Benchmarks
    data_overrides: list[str] = field(default_factory=list)   # e.g. data.root=... (smoke)
    jobs: int = 1
    log: Callable[[str], None] = print


# ---- runs ----------------------------------------------------------------------------------------

def overrides(ctx: Context, table: str | None) -> list[str]:
    out = [*ctx.budget.train_overrides, *ctx.data_overrides]
    if table is not None and table in ctx.budget.epochs:
        out.append(f"train.epochs={ctx.budget.epochs[table]}")
    return out


def encoder_run(ctx: Context) -> Run:
    """The shared frozen encoder's run: specs.ENCODER at the main table's length."""
    return make_run(specs.ENCODER, specs.ENCODER_SEED, overrides(ctx, "main"), ctx.work)


def row_runs(spec: TableSpec, seeds: int, ctx: Context) -> dict[str, list[Run]]:
    """The training runs of each learned row (one per seed)."""
    out = {}
    encoder = None
    for row in spec.rows:
        if row.recipe is None:
            continue
        frozen = row.recipe.frozen_vision and ctx.budget.frozen_vision
        if frozen and encoder is None:
            encoder = encoder_run(ctx)
        out[row.key] = [make_run(row.recipe, s, overrides(ctx, spec.name), ctx.work,
                                 encoder if frozen else None) for s in range(seeds)]
    return out


def train_missing(runs: list[Run], ctx: Context) -> None:
    """Train every run without done.json, encoders first: one job in this process, several in
    subprocesses ``ctx.jobs`` at a time. A SIGTERM stops training with a checkpoint (so does
    Ctrl-C with subprocesses); the next call continues the stopped runs."""
    todo: dict[str, Run] = {}
    for r in runs:
        for x in ([r.encoder] if r.encoder else []) + [r]:
            if not x.done:
                todo.setdefault(x.key, x)
    if not todo:
        return
    ctx.log(f"[train] {len(todo)} runs to train or continue, {ctx.jobs} at a time")
    pending = sorted(todo.values(), key=lambda r: r.encoder is not None)
    if ctx.jobs == 1:
        for run in pending:
            ctx.log(f"[train] start {run.dir.name} (log {run.dir / 'train.log'})")
            t0 = time.perf_counter()
            code = train_in_process(run)
            if code != 0 or not run.done:
                raise RuntimeError(f"training {run.dir} stopped (exit status {code}) before its "
                                   "end; the same command continues it")
            ctx.log(f"[train] {run.dir.name} done in {time.perf_counter() - t0:.0f} s "
                    f"({run.result()['stop_reason']}, step {run.result()['step']})")
        return
    active: list[tuple[Run, subprocess.Popen, float]] = []
    stopping = False

    def stop(*_):
        nonlocal stopping
        stopping = True
        for _, proc, _ in active:
            if proc.poll() is None:
                proc.send_signal(signal.SIGTERM)

    old = signal.signal(signal.SIGTERM, stop)
    try:
        while pending or active:
            for item in list(active):
                run, proc, t0 = item
                if proc.poll() is None:
                    continue
                active.remove(item)
                if proc.returncode != 0 or not run.done:
                    stop()
                    tail = (run.dir / "train.log").read_text()[-3000:]
                    raise RuntimeError(f"training {run.dir} exited {proc.returncode}"
                                       + ("" if stopping else f":\n{tail}"))
                ctx.log(f"[train] {run.dir.name} done in {time.perf_counter() - t0:.0f} s "
                        f"({run.result()['stop_reason']}, step {run.result()['step']})")
            ready = [r for r in pending if r.encoder is None or r.encoder.done]
            while ready and len(active) < ctx.jobs and not stopping:
                run = ready.pop(0)
                pending.remove(run)
                ctx.log(f"[train] start {run.dir.name} (log {run.dir / 'train.log'})")
                active.append((run, start_training(run), time.perf_counter()))
            if pending and not active and not ready:
                raise RuntimeError("training: runs wait for an encoder that is not scheduled")
            time.sleep(0.5)
    except KeyboardInterrupt:
        stop()
        for _, proc, _ in active:
            proc.wait()
        raise
    finally:
        signal.signal(signal.SIGTERM, old)


# ---- measurement ---------------------------------------------------------------------------------

def row_planners(row: Row, runs: dict[str, list[Run]]) -> list[str | Path]:
    """What is evaluated for a row: one exported file per seed, or the reference planner."""
    if row.recipe is None:
        return [row.planner]
    return [export_file(r, row.command_override) for r in runs[row.key]]


def source_rows(spec: TableSpec, planners: dict[str, list], ctx: Context
                ) -> dict[str, dict[str, list[list[dict]]]]:
    """source -> row key -> one list of rows per seed."""
    out: dict[str, dict[str, list[list[dict]]]] = {}
    for source in SOURCES[spec.name]:
        out[source] = {}
        for row in spec.rows:
            if not row.measured:
                continue
            out[source][row.key] = [
                measure.rows(p, source, ctx.bench, f"{row.key}#{i}")
                for i, p in enumerate(planners[row.key])]
    return out


def _parts(source: str, rows: list[dict], maneuvers: list[str]) -> dict:
    if source == "openloop":
        return measure.openloop_parts(rows)
    if source == "junctions":
        return measure.junction_parts(rows, maneuvers)
    return measure.closed_loop_parts(rows, specs.FAMILIES)


def _cell(boot: SeedClusterBootstrap, parts: list[dict], key: str) -> dict:
    if key == "multi_ability_mean":
        cell = boot.mean_of([[p[f"multi_ability/{f}"] for p in parts] for f in specs.FAMILIES])
    elif key not in parts[0]:
        return {"na": NA_NO_EDITS if key.startswith("responsiveness/") else "n/a"}
    else:
        cell = boot.estimate([p[key] for p in parts])
    if not any(math.isfinite(v) for v in cell["per_seed"]):
        return {"na": NA_NO_DATA, "n": 0.0, "seeds": cell["seeds"]}
    return cell


COMPARE_KEYS = {"command": ("pdms", "wrong_branch_rate", "responsiveness/mirror/follows"),
                "sng": ("pdms", "wrong_branch_rate", "responsiveness/mirror/follows"),
                "main": ("pdms", "wrong_branch_rate", "success_rate"),
                "closed_loop": ("driving_score", "success_rate")}


def comparison_pairs(spec: TableSpec) -> list[tuple[str, str]]:
    """(a, b) row keys whose paired difference a - b the table reports."""
    keys = [r.key for r in spec.rows if r.measured]
    if spec.name == "command":
        pairs = []
        for group in dict.fromkeys(r.group for r in spec.rows):
            rows = [r for r in spec.rows if r.group == group]
            base = next(r for r in rows if r.command_override == "as_given")
            pairs += [(r.key, base.key) for r in rows if r is not base]
        return pairs
    if spec.name == "sng":
        best = "sng_6_path4x10_tbt"
        return [(best, k) for k in keys if k != best]
    learned = {r.recipe.name: r.key for r in spec.rows if r.recipe is not None}
    want = [("sng_vla_tiny", "transfuser_command"), ("transfuser_sng", "transfuser_command"),
            ("sng_vla_tiny", "transfuser_sng")]
    return [(learned[a], learned[b]) for a, b in want if a in learned and b in learned]


def measure_table(spec: TableSpec, runs: dict[str, list[Run]], ctx: Context) -> dict:
    planners = {r.key: row_planners(r, runs) for r in spec.rows if r.measured}
    by_source = source_rows(spec, planners, ctx)
    cells: dict[str, dict[str, dict]] = {r.key: {} for r in spec.rows}
    parts_by: dict[str, dict[str, list[dict]]] = {}
    boots: dict[str, SeedClusterBootstrap] = {}
    sizes = {}
    for source, per_row in by_source.items():
        first = next(iter(per_row.values()))[0]
        clusters = np.array([r["cluster"] for r in first])
        boots[source] = SeedClusterBootstrap(clusters, ctx.budget.resamples,
                                             min_clusters=ctx.budget.min_clusters)
        maneuvers = sorted({r["maneuver"] for r in first}) if source == "junctions" else []
        sizes[source] = {"n": len(first), "clusters": len(set(clusters.tolist()))}
        for key, seeds in per_row.items():
            if any([r["cluster"] for r in rows] != clusters.tolist() for rows in seeds):
                raise RuntimeError(f"{source}: {key}'s rows are not over the same samples")
            parts_by.setdefault(source, {})[key] = [_parts(source, rows, maneuvers)
                                                    for rows in seeds]
    for row in spec.rows:
        for col in spec.columns:
            if not row.measured:
                cells[row.key][col.key] = {"na": row.note}
                continue
            src = col.source if col.source in parts_by else None
            if src is None:
                raise RuntimeError(f"column {col.key}: source {col.source} not measured")
            cells[row.key][col.key] = _cell(boots[src], parts_by[src][row.key], col.key)
    comparisons = []
    for a, b in comparison_pairs(spec):
        for key in COMPARE_KEYS[spec.name]:
            src = next(c.source for c in spec.columns if c.key == key)
            pa, pb = parts_by[src][a], parts_by[src][b]
            if key not in pa[0] or key not in pb[0] or len(pa) != len(pb):
                continue
            d = boots[src].difference([p[key] for p in pa], [p[key] for p in pb])
            comparisons.append({"a": a, "b": b, "key": key, **d})
    return {"cells": cells, "comparisons": comparisons, "sizes": sizes}


def git_commit() -> str:
    from sng.eval.junctions import git_commit as commit

    return commit()


def run_table(name: str, seeds: int | None, ctx: Context, command: list[str]) -> dict:
    """Train what is missing, evaluate, and return the table's JSON."""
    t0 = time.perf_counter()
    utc = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M")
    commit = git_commit()
    load_before = round(os.getloadavg()[0], 2)
    spec = specs.table_spec(name)
    seeds = seeds or ctx.budget.seeds.get(name, spec.default_seeds)
    runs = row_runs(spec, seeds, ctx)
    train_missing([r for rs in runs.values() for r in rs], ctx)
    result = measure_table(spec, runs, ctx)
    encoder = next((r.encoder for rs in runs.values() for r in rs if r.encoder), None)
    rows = []
    for row in spec.rows:
        rs = runs.get(row.key, [])
        rows.append({
            "key": row.key, "label": row.label, "group": row.group,
            "planner": row.planner or None, "measured": row.measured, "note": row.note,
            "recipe": row.recipe.name if row.recipe else None,
            "config": row.recipe.config if row.recipe else None,
            "command_override": row.command_override,
            "frozen_vision": bool(rs and rs[0].encoder is not None),
            "runs": [r.describe() for r in rs], "paper": row.paper,
            "cells": result["cells"][row.key]})
    table = {
        "format": TABLE_FORMAT, "table": name, "title": spec.title, "budget": ctx.budget.name,
        "seeds": seeds, "columns": [vars(c) for c in spec.columns], "rows": rows,
        "comparisons": result["comparisons"], "sizes": result["sizes"],
        "paper_ref": spec.paper_ref,
        "encoder": encoder.describe() if encoder else None,
        "data": {"training": sorted({r["runs"][0]["data_hash"] for r in rows if r["runs"]}),
                 **ctx.bench.data()},
        "scorer": measure.scorer_version(),
        "interval": {"confidence": 0.95, "resamples": ctx.budget.resamples,
                     "method": "two-level percentile bootstrap: evaluation clusters (scene / "
                               "route) x training seeds (sng.experiments.stats)",
                     "min_clusters": ctx.budget.min_clusters},
        "meta": {"command": shlex.join(command), "commit": commit, "utc": utc,
                 "cpus": os.cpu_count(), "load_before": load_before,
                 "load_after": round(os.getloadavg()[0], 2),
                 "wall_s": round(time.perf_counter() - t0, 1),
                 "train_cpu_s": round(sum(r.get("train_cpu_s", 0.0) for row in rows
                                          for r in row["runs"]), 1)},
    }
    table["findings"] = findings(table) if ctx.budget.name == "full" else []
    return table


# ---- checks, findings ------------------------------------------------------------------------

def check_cells(table: dict) -> list[str]:
    """Problems with the table's shape or cells: every measured cell a finite value with a
    finite interval (none is computed from fewer than the budget's min_clusters clusters: then
    the value alone), except a declared n/a: a planner that takes no navigation edits
    (NA_NO_EDITS) or a ratio whose denominator is 0 for every seed (NA_NO_DATA)."""
    spec = specs.table_spec(table["table"])
    problems = []
    if [r["key"] for r in table["rows"]] != [r.key for r in spec.rows]:
        problems.append("rows differ from the spec")
    if [c["key"] for c in table["columns"]] != [c.key for c in spec.columns]:
        problems.append("columns differ from the spec")
    for row in table["rows"]:
        for col in spec.columns:
            cell = row["cells"].get(col.key)
            where = f"{row['key']} / {col.key}"
            if cell is None:
                problems.append(f"{where}: missing")
            elif "na" in cell:
                if row["measured"] and cell["na"] not in DECLARED_NA:
                    problems.append(f"{where}: {cell['na']}")
            elif not math.isfinite(_num(cell["value"])) or (
                    cell["clusters"] >= table["interval"]["min_clusters"]
                    and not all(math.isfinite(_num(v)) for v in cell["ci"])):
                problems.append(f"{where}: value {cell['value']} interval {cell['ci']}")
    return problems


def _v(table: dict, key: str, col: str) -> float | None:
    row = next((r for r in table["rows"] if r["key"] == key), None)
    cell = row["cells"].get(col) if row else None
    return None if cell is None or "na" in cell else cell["value"]


def _diff(table: dict, a: str, b: str, col: str) -> dict | None:
    return next((c for c in table["comparisons"] if (c["a"], c["b"], c["key"]) == (a, b, col)),
                None)


def _pts(d: dict) -> str:
    """A difference in points (x 100) with its interval."""
    lo, hi = (_num(x) for x in d["ci"])
    ci = f" [{100 * lo:+.1f}, {100 * hi:+.1f}]" if math.isfinite(lo) else ""
    return f"{100 * d['difference']:+.1f}{ci}"


BARELY_PDMS = 0.01    # [PDMS 0..1] "barely matters": the paper's largest change is 0.7 points


def findings(table: dict) -> list[dict]:
    """The paper's claims, each with a verdict (holds / does not hold / undecided) and numbers
    from this table (PDMS in points, rates in %)."""
    name, out = table["table"], []
    if name == "command":
        for group in dict.fromkeys(r["group"] for r in table["rows"]):
            base = next(r for r in table["rows"]
                        if r["group"] == group and r["command_override"] == "as_given")
            diffs = [(r["label"], _diff(table, r["key"], base["key"], "pdms"))
                     for r in table["rows"] if r["group"] == group and r is not base]
            diffs = [(lab, d) for lab, d in diffs if d]
            worst = max(diffs, key=lambda x: abs(x[1]["difference"]))
            holds = all(abs(d["difference"]) < BARELY_PDMS for _, d in diffs)
            text = "; ".join(f"{lab} {_pts(d)}" for lab, d in diffs)
            out.append({"claim": f"{group}: the command barely changes PDMS (paper: Transfuser "
                                 "84.0 as given, 84.2-84.7 random / fixed / removed)",
                        "verdict": "holds" if holds else "does not hold",
                        "numbers": f"PDMS difference to the command as given, points: {text} "
                                   f"(largest: {worst[0]})"})
            resp = base["cells"].get("responsiveness/mirror/follows", {})
            if "value" in resp:
                lo = resp["ci"][0]
                out.append({"claim": f"{group}: at junctions the plan follows the command "
                                     "(mirrored navigation, junction benchmark)",
                            "verdict": "holds" if lo > 0.05 else "does not hold",
                            "numbers": f"follows {100 * resp['value']:.1f} % "
                                       f"[{100 * resp['ci'][0]:.1f}, {100 * resp['ci'][1]:.1f}]"})
    elif name == "sng":
        pdms = {r["key"]: _v(table, r["key"], "pdms") for r in table["rows"]}
        best = max(pdms, key=lambda k: pdms[k])
        worse = [(k, _diff(table, "sng_6_path4x10_tbt", k, "pdms")) for k in pdms
                 if k != "sng_6_path4x10_tbt"]
        clear = all(d and d["excludes_zero"] and d["difference"] > 0 for _, d in worse)
        out.append({"claim": "path 4 x 10 m + TBT (ID 6) has the best PDMS (paper: 88.2, "
                             "next 87.7)",
                    "verdict": ("holds" if clear else "undecided: best, but not by more than "
                                "the intervals") if best == "sng_6_path4x10_tbt"
                    else "does not hold",
                    "numbers": f"best row {best} PDMS {100 * pdms[best]:.1f}; ID 6 minus each: "
                               + "; ".join(f"{k.split('_')[1]} {_pts(d)}" for k, d in worse
                                           if d)})
        for a, b, claim in (("sng_6_path4x10_tbt", "sng_1_command",
                             "the SNG beats the command (ID 6 vs 1; paper +2.1 PDMS)"),
                            ("sng_6_path4x10_tbt", "sng_5_path4x10",
                             "TBT adds to the path (ID 6 vs 5; paper +0.5)")):
            d = _diff(table, a, b, "pdms")
            w = _diff(table, a, b, "wrong_branch_rate")
            if d:
                verdict = ("holds" if d["excludes_zero"] and d["difference"] > 0 else
                           "does not hold" if d["excludes_zero"] else "undecided")
                out.append({"claim": claim, "verdict": verdict,
                            "numbers": f"PDMS {_pts(d)} points" + (
                                f", wrong-branch rate {_pts(w)} %" if w else "")})
    elif name in ("main", "closed_loop"):
        col = "pdms" if name == "main" else "driving_score"
        keys = {r["recipe"]: r["key"] for r in table["rows"] if r["recipe"]}
        if {"sng_vla_tiny", "transfuser_command"} <= set(keys):
            d = _diff(table, keys["sng_vla_tiny"], keys["transfuser_command"], col)
            if d:
                verdict = ("holds" if d["excludes_zero"] and d["difference"] > 0 else
                           "does not hold" if d["excludes_zero"] else "undecided")
                out.append({"claim": "SNG-VLA beats Transfuser + command "
                                     + ("(paper: PDMS 88.24 vs 84.0)" if name == "main" else
                                        "in closed loop"),
                            "verdict": verdict, "numbers": f"{col} {_pts(d)}"})
    return out


# ---- rendering -----------------------------------------------------------------------------------

def _num(x: float | None) -> float:
    """A JSON number (NaN is written as null)."""
    return float("nan") if x is None else float(x)


def fmt_cell(cell: dict, col: dict) -> str:
    if "na" in cell:
        return {NA_NO_EDITS: "n/a", NA_NO_DATA: "no data"}.get(cell["na"], "not measured")
    s, d = col["scale"], col["digits"]
    v, lo, hi = (_num(x) for x in (cell["value"], *cell["ci"]))
    if not math.isfinite(v):
        return "-"
    ci = f" [{s * lo:.{d}f}, {s * hi:.{d}f}]" if math.isfinite(lo) else ""
    return f"{s * v:.{d}f}{ci}"


def _cell_table(table: dict) -> list[str]:
    cols = table["columns"]
    paper_cols = [c for c in cols if any(c["key"] in r["paper"] for r in table["rows"])]
    grouped = any(r["group"] for r in table["rows"])
    head = ((["planner"] if grouped else []) + ["row"] + [c["head"] for c in cols]
            + [f"paper {c['head']}" for c in paper_cols])
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in table["rows"]:
        label = r["label"] + (" †" if r["frozen_vision"] else "")
        cells = (([r["group"]] if grouped else []) + [label]
                 + [fmt_cell(r["cells"][c["key"]], c) for c in cols]
                 + [(f"{r['paper'][c['key']]:.1f}" if c["key"] in r["paper"] else "")
                    for c in paper_cols])
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def _header(table: dict) -> list[str]:
    m, d, sc, iv = table["meta"], table["data"], table["scorer"], table["interval"]
    run = (f"Budget **{table['budget']}**, {table['seeds']} training seed(s) per learned row; "
           f"commit `{m['commit'][:12]}`; {m['utc']} UTC, {m['cpus']} CPUs, load "
           f"{m['load_before']} -> {m['load_after']}, {m['wall_s']:.0f} s wall (training CPU "
           f"{m['train_cpu_s']:.0f} s). Scorer: {sc['rules']}, code sha256:"
           f"{sc['code_sha256']}.")
    data = ("Data: training " + ", ".join(f"`{h[:19]}`" for h in d["training"]) + "; "
            + _data_line(table))
    cells = (f"Cells: mean over seeds [{round(100 * iv['confidence'])} % interval: "
             f"{iv['method']}, {iv['resamples']} resamples; none from fewer than "
             f"{iv['min_clusters']} clusters]. PDM columns, rates and responsiveness in %; "
             "responsiveness = share of junction samples whose plan follows the mirrored "
             "navigation (path and TBT mirrored, command swapped; eval README); n/a: the "
             "planner takes no navigation input; no data: no sample the ratio applies to (e.g. "
             "no junction where the plan decided a branch). Paper "
             f"columns: {table['paper_ref']} (another world: compare orderings, not values).")
    return [f"### {table['title']}", "", f"`{m['command']}`", "", run, "", data, "", cells, ""]


def _comparison_lines(table: dict) -> list[str]:
    keys = list(dict.fromkeys(c["key"] for c in table["comparisons"]))
    heads = {c["key"]: c["head"] for c in table["columns"]}
    intro = ("Paired differences in points (a - b: same samples, same cluster and seed draws; "
             "`*`: the interval excludes 0):")
    lines = [intro, "", "| a | b | " + " | ".join(heads[k] for k in keys) + " |",
             "|---|---|" + "---|" * len(keys)]
    for a, b in dict.fromkeys((c["a"], c["b"]) for c in table["comparisons"]):
        cells = []
        for k in keys:
            c = _diff(table, a, b, k)
            ok = c is not None and math.isfinite(_num(c["difference"]))
            cells.append(_pts(c) + (" *" if c["excludes_zero"] else "") if ok else "-")
        lines.append(f"| {a} | {b} | " + " | ".join(cells) + " |")
    return [*lines, ""]


SMOKE_NOTE = ("**These are {budget} numbers** (a few training steps on a tiny generated "
              "dataset, a handful of samples and routes): they check that the pipeline runs end "
              "to end and mean nothing about the planners.")


def markdown(table: dict) -> str:
    out = [*_header(table), *_cell_table(table), ""]
    if any(r["frozen_vision"] for r in table["rows"]):
        e = table["encoder"]
        note = (f"† trained with the shared frozen vision encoder: the vision tower of "
                f"`{e['config']}` seed {e['seed']} (run `{e['key'][:12]}`), frozen, its "
                "tokens cached (sng.experiments.frozen); every other weight trained per row.")
        out += [note, ""]
    if table["comparisons"]:
        out += _comparison_lines(table)
    if table["budget"] != "full":
        out += [SMOKE_NOTE.format(budget=table["budget"]), ""]
    elif table["findings"]:
        out += ["Findings (the paper's claims in this world):", ""]
        out += [f"- {f['claim']}: **{f['verdict']}**. {f['numbers']}."
                for f in table["findings"]]
        out.append("")
    return "\n".join(out)


def _data_line(table: dict) -> str:
    d, z = table["data"], table["sizes"]
    parts = []
    if "openloop" in z:
        o = d["openloop"]
        parts.append(f"open loop `{o['root']}` {o['split']} ({z['openloop']['n']} samples, "
                     f"{z['openloop']['clusters']} scenes, `{o['hash'][:19]}`)")
    if "junctions" in z:
        j = d["junctions"]
        parts.append("junction benchmark " + ", ".join(f"`{r}`" for r in j["roots"])
                     + f" ({z['junctions']['n']} samples, {z['junctions']['clusters']} scenes, "
                     + ", ".join(f"`{h[:19]}`" for h in j["hash"]) + ")")
    if "closed_loop" in z:
        c = d["closed_loop"]
        parts.append(f"closed loop {c['suite']} ({len(c['routes'])} routes)")
    return "; ".join(parts) + "."


def plot(table: dict, path: Path) -> None:
    """The first column per row with its interval; the paper's value as a marker."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    col = table["columns"][0]
    rows = [r for r in table["rows"] if r["measured"]]
    vals = [col["scale"] * r["cells"][col["key"]].get("value", float("nan")) for r in rows]
    lo = [col["scale"] * r["cells"][col["key"]].get("ci", [np.nan])[0] for r in rows]
    hi = [col["scale"] * r["cells"][col["key"]].get("ci", [np.nan, np.nan])[1] for r in rows]
    err = np.array([[max(v - a, 0) if math.isfinite(a) else 0 for v, a in zip(vals, lo)],
                    [max(b - v, 0) if math.isfinite(b) else 0 for v, b in zip(vals, hi)]])
    labels = [(r["group"] + ": " if r["group"] else "") + r["label"] for r in rows]
    fig, ax = plt.subplots(figsize=(7, 0.9 + 0.32 * len(rows)))
    y = np.arange(len(rows))
    ax.barh(y, vals, xerr=err, color="#4c72b0", alpha=0.8, capsize=2, label="this world")
    paper = [(i, r["paper"][col["key"]]) for i, r in enumerate(rows) if col["key"] in r["paper"]]
    if paper:
        ax.plot([p for _, p in paper], [i for i, _ in paper], "k|", markersize=12,
                label="paper")
    ax.set_yticks(y, labels, fontsize=7)
    ax.invert_yaxis()
    ax.set_xlabel(col["head"])
    ax.set_title(f"{table['title']} ({table['budget']} budget)", fontsize=9)
    ax.legend(fontsize=7, loc="lower right")
    ax.grid(True, axis="x", alpha=0.3)
    fig.savefig(path, dpi=90, bbox_inches="tight")
    plt.close(fig)


def write(table: dict, results: Path) -> list[Path]:
    from sng.eval.report import _clean

    results.mkdir(parents=True, exist_ok=True)
    name = table["table"]
    paths = [results / f"{name}.json", results / f"{name}.md", results / f"{name}.png"]
    paths[0].write_text(json.dumps(_clean(table), indent=1, sort_keys=True) + "\n")
    paths[1].write_text(markdown(table) + "\n")
    plot(table, paths[2])
    return paths


PAGE_INTRO = """# The paper's tables in this world

Generated by `python/reproduce.py --render` from `results/<table>.json` (each written by
`python/reproduce.py --table <table> --budget full`); do not edit by hand. How the tables are
made, what they cost and what is shortcut: `python/sng/experiments/README.md`.
"""


def render_docs(results: Path, page: Path) -> Path:
    """The docs page: every table under ``results`` in TABLES order, with its plot."""
    parts = [PAGE_INTRO]
    found = 0
    for name in specs.TABLES:
        path = results / f"{name}.json"
        if not path.is_file():
            parts += [f"### {specs.table_spec(name).title}", "",
                      f"Not produced yet: `python/reproduce.py --table {name} --budget full`.",
                      ""]
            continue
        table = json.loads(path.read_text())
        found += 1
        image = os.path.relpath(results / f"{name}.png", page.parent)
        parts += [markdown(table), f"![{name}]({image})", ""]
    page.parent.mkdir(parents=True, exist_ok=True)
    page.write_text("\n".join(parts))
    print(f"{found} tables -> {page}", file=sys.stderr)
    return page
