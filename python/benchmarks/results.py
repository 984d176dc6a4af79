"""Benchmark results as data: JSON records under docs/results/ and the page generated from them,
docs/results.md (the project's measured numbers live there, not in READMEs). `make bench`
(scripts/bench.sh) writes one record per benchmark through this module and renders the page.

A record is {"meta": ..., "kind": ..., "data": ...}: meta holds the command, the commit (and
whether the tree had uncommitted changes), the UTC time, the machine's CPU count, the load
average before and after the run and its wall time; kind names the renderer below.

  # a benchmark of python/benchmarks that takes --json writes its record itself:
  .venv/bin/python python/benchmarks/expert_pdms.py --json docs/results/expert_pdms.json
  # a command that writes its own JSON (sng-eval), wrapped:
  .venv/bin/python python/benchmarks/results.py record closedloop_default --kind closedloop \\
      --from /tmp/cl/closedloop.json -- .venv/bin/python -m sng.eval.cli closedloop \\
      --planners expert_replay,pdm_closed,constant_velocity --suite default --seed 0 --out /tmp/cl
  # Google Benchmark:
  .venv/bin/python python/benchmarks/results.py record pdm_benchmark --kind gbench \
      --from /tmp/pdm_benchmark.json -- build/bin/pdm_benchmark --benchmark_min_time=0.2 \
      --benchmark_out=/tmp/pdm_benchmark.json --benchmark_out_format=json
  # a benchmark that prints its table: the printed text is the record (kind "text"):
  .venv/bin/python python/benchmarks/results.py record sng_batch --kind text -- \
      .venv/bin/python python/benchmarks/sng_batch.py
  # the page:
  .venv/bin/python python/benchmarks/results.py render
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
import os
import platform
import shlex
import subprocess
import sys
import time
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[2]
RESULTS_DIR = REPO_ROOT / "docs" / "results"
PAGE = REPO_ROOT / "docs" / "results.md"


def _git(*args: str) -> str:
    try:
        return subprocess.run(["git", "-C", str(REPO_ROOT), *args], check=True,
                              capture_output=True, text=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return ""


def start(command: list[str] | None = None) -> dict:
    """Metadata at the start of a run (pass it to finish)."""
    status = _git("status", "--porcelain", "--untracked-files=no", "--", "python", "cpp",
                  ":(exclude)*.md")
    return {"command": shlex.join(command if command is not None else [sys.argv[0], *sys.argv[1:]]),
            "commit": _git("rev-parse", "HEAD") or "unknown",
            "dirty": bool(status),
            "utc": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M"),
            "cpus": os.cpu_count(), "python": platform.python_version(),
            "load_before": round(os.getloadavg()[0], 2), "_t0": time.perf_counter()}


def finish(meta: dict) -> dict:
    out = {k: v for k, v in meta.items() if not k.startswith("_")}
    out["load_after"] = round(os.getloadavg()[0], 2)
    out["wall_s"] = round(time.perf_counter() - meta["_t0"], 1)
    return out


def write_record(path: Path, kind: str, data: dict, meta: dict) -> None:
    """Write a record (meta from start(), finished here)."""
    if kind not in RENDERERS:
        raise ValueError(f"write_record: unknown kind {kind!r}, expected one of "
                         f"{sorted(RENDERERS)}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"kind": kind, "meta": finish(meta), "data": data}, indent=1,
                               sort_keys=True, allow_nan=True) + "\n")
    print(f"record -> {path}")


# ---- renderers: data -> markdown ----------------------------------------------------------------

def _f(v, digits: int = 2, scale: float = 1.0) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{scale * v:.{digits}f}" if isinstance(v, (int, float)) else str(v)


def _table(head: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


PDM_COLUMNS = [("pdms", "PDMS"), ("nc", "NC"), ("dac", "DAC"), ("ttc", "TTC"), ("c", "C"),
               ("ep", "EP")]


def render_expert_pdms(data: dict) -> str:
    rows = [[split, str(m["scenes"]), *(_f(m[k], 2, 100) for k, _ in PDM_COLUMNS)]
            for split, m in data["splits"].items()]
    return (f"Dataset `{data['dataset']}`; expert replay scored against the PDM-Closed-style "
            f"reference, mean over samples [%].\n\n"
            + _table(["split", "samples", *(h for _, h in PDM_COLUMNS)], rows))


def render_pdm_score(data: dict) -> str:
    rows = [[r["mode"], r["impl"], _f(r["scenes_per_s"], 1), _f(r["ms_per_scene"], 2),
             _f(r["vs_baseline"], 2) + "x"] for r in data["rows"]]
    t = data["tracking"]
    if "max_pdms_diff" in data:   # records before the Python baseline was dropped
        head = (f"{data['scenes']} scenes x 12 objects, one thread; baseline: the Python "
                f"references of the tests patched in, on the first "
                f"{data.get('baseline_scenes', '?')} scenes; max |PDMS(C++) - PDMS(reference)| "
                f"there = {data['max_pdms_diff']:.1e}.")
        tracking = (f"numpy {t['numpy_us_per_plan']:.2f} us/plan, C++ "
                    f"{t['cpp_us_per_plan']:.2f} us/plan.")
    else:
        head = (f"{data['scenes']} scenes x 12 objects, C++ hot loops, one thread; baseline: "
                f"the per-scene row.")
        tracking = f"C++ {t['cpp_us_per_plan']:.2f} us/plan."
    return (head + "\n\n"
            + _table(["mode", "implementation", "scenes/s", "ms/scene", "vs baseline"], rows)
            + f"\n\nTracking simulation alone, {t['plans']} plans, one batch (best of 3): "
            + tracking)


def render_tracker_comfort(data: dict) -> str:
    rows = [[r["tracker"], _f(r["c_pct"], 2)] for r in data["rows"]]
    return (f"{data['plans']} expert replans (suite {data['suite']}, seed {data['seed']}), "
            f"C of each tracker variant [%].\n\n" + _table(["tracker", "C [%]"], rows))


def render_expert_ep_loss(data: dict) -> str:
    rows = [[r["category"], str(r["replans"]), _f(r["points"], 2)] for r in data["rows"]]
    return (f"{data['replans']} expert replans (suite {data['suite']}, seed {data['seed']}): "
            f"mean EP {_f(data['mean_ep'], 2, 100)} %, loss {_f(data['points'], 2)} PDMS points "
            f"(5/12 x (1 - EP), averaged over all replans), by category.\n\n"
            + _table(["category", "replans", "PDMS points"], rows))


def render_closedloop(data: dict) -> str:
    head = ["planner", "DS", "SR", "RC", "Efficiency", "Comfortness", "Multi-Ability",
            "PDMS (replans)", "NC", "DAC", "TTC", "C", "EP", "replans"]
    # the node's rows (sng.eval.closed_loop_metrics.driver_shares): who drove its cycles
    drivers = any(s.get("guard_share") is not None for s in data["summary"].values())
    if drivers:
        head += ["guard drove %", "braked %"]
    rows = []
    for name, s in data["summary"].items():
        pdm = s.get("pdm") or {}
        rows.append([name, *(_f(s.get(k)) for k in ("driving_score", "success_rate",
                                                       "route_completion", "efficiency",
                                                       "comfortness", "multi_ability_mean")),
                     *(_f(pdm.get(k)) for k, _ in PDM_COLUMNS), str(s.get("plans_scored", "-"))]
                    + ([_f(s.get("guard_share")), _f(s.get("brake_share"))] if drivers else []))
    return "Scores in %; PDM sub-metrics: mean over every 2 Hz replan.\n\n" + _table(head, rows)


def render_demo(data: dict) -> str:
    """sng.runtime.demo's demo.json (scripts/demo.sh)."""
    cl, pdm = data["closed_loop"], data["pdm"]
    row = [data["route"], _f(cl["driving_score"], 1, 100), _f(cl["completion"], 1, 100),
           str(data["plans"]), str(data["plans_scored"]),
           *(_f(pdm.get(k), 2, 100) for k, _ in PDM_COLUMNS)]
    drivers = data.get("driver_counts")      # who drove (the node with its guard)
    who = f"; who drove {drivers}" if drivers else ""
    return (f"Model `{data['model']}`, plans by status {data['status_counts']}{who}.\n\n"
            + _table(["route", "DS", "RC", "plans", "scored", *(h for _, h in PDM_COLUMNS)],
                     [row]))


def render_openloop(data: dict) -> str:
    rows = [[name, str(s.get("scenes", "-")), *(_f(s.get(k), 2, 100) for k, _ in PDM_COLUMNS)]
            for name, s in data["summary"].items()]
    return ("Mean over scenes [%].\n\n"
            + _table(["planner", "scenes", *(h for _, h in PDM_COLUMNS)], rows))


def render_text(data: dict) -> str:
    """What a benchmark printed (its tables), verbatim."""
    return "```\n" + data["stdout"].rstrip("\n") + "\n```"


def render_gbench(data: dict) -> str:
    """Google Benchmark's JSON (--benchmark_out_format=json)."""
    rows = []
    for b in data["benchmarks"]:
        if b.get("run_type") == "aggregate" and b.get("aggregate_name") != "median":
            continue
        rate = b.get("items_per_second")
        rows.append([b["name"], _f(b["real_time"], 1), _f(b["cpu_time"], 1), b["time_unit"],
                     _f(rate, 0) if rate else "-"])
    return _table(["benchmark", "real time", "CPU time", "unit", "items/s"], rows)


RENDERERS = {"expert_pdms": render_expert_pdms, "gbench": render_gbench, "demo": render_demo,
             "pdm_score": render_pdm_score, "tracker_comfort": render_tracker_comfort,
             "expert_ep_loss": render_expert_ep_loss, "closedloop": render_closedloop,
             "openloop": render_openloop, "text": render_text}


def render(results_dir: Path, page: Path) -> None:
    records = sorted(Path(results_dir).glob("*.json"))
    intro = ("Generated by `make bench` (scripts/bench.sh): each benchmark writes its record "
             "to `docs/results/`, then `python/benchmarks/results.py render` writes this page. "
             "Records of the longer measurements (`BENCH=full make bench`, closed-loop suites, "
             "the analyses of `python/analyses/`) come from the command shown in their section. "
             "Machine load is the 1-minute load average; the machine is shared, so times are "
             "noisy and scores are not (they are deterministic).")
    out = ["# Measured results", "", intro, ""]
    for path in records:
        rec = json.loads(path.read_text())
        meta, kind = rec["meta"], rec["kind"]
        if kind not in RENDERERS:
            raise ValueError(f"{path}: unknown kind {kind!r}")
        dirty = " (uncommitted changes)" if meta.get("dirty") else ""
        run = (f"Commit `{meta['commit'][:10]}`{dirty}, {meta['utc']} UTC, {meta['cpus']} CPUs, "
               f"load {meta['load_before']} -> {meta['load_after']}, {meta['wall_s']} s.")
        out += [f"## {path.stem}", "", f"`{meta['command']}`", "", run, "",
                RENDERERS[kind](rec["data"]), ""]
    page.parent.mkdir(parents=True, exist_ok=True)
    page.write_text("\n".join(out))
    print(f"{len(records)} records -> {page}")


def run_capturing(command: list[str]) -> str:
    """Run a command, echo its stdout line by line as it comes (progress) and return it."""
    lines = []
    with subprocess.Popen(command, stdout=subprocess.PIPE, text=True, bufsize=1) as proc:
        assert proc.stdout is not None
        for line in proc.stdout:
            sys.stdout.write(line)
            sys.stdout.flush()
            lines.append(line)
    if proc.returncode != 0:
        raise subprocess.CalledProcessError(proc.returncode, command)
    return "".join(lines)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="results.py", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="cmd", required=True)
    rec = sub.add_parser("record", usage="results.py record NAME --kind KIND [--from PATH] -- CMD",
                         help="run a command and keep the JSON it writes (or, with --kind text, "
                              "what it prints) as a record")
    rec.add_argument("name", help="record name: the record is DIR/NAME.json, its page section NAME")
    rec.add_argument("--kind", required=True, choices=sorted(RENDERERS),
                     help="how the page renders the record; 'text' keeps the command's stdout")
    rec.add_argument("--from", dest="source", type=Path, default=None,
                     help="the JSON file the command writes (required unless --kind text)")
    rec.add_argument("--dir", type=Path, default=RESULTS_DIR,
                     help=f"folder of the records (default {RESULTS_DIR.relative_to(REPO_ROOT)})")
    ren = sub.add_parser("render", help="write the results page from every record of --dir")
    ren.add_argument("--dir", type=Path, default=RESULTS_DIR,
                     help=f"folder of the records (default {RESULTS_DIR.relative_to(REPO_ROOT)})")
    ren.add_argument("--out", type=Path, default=PAGE,
                     help=f"the page to write (default {PAGE.relative_to(REPO_ROOT)})")
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    command = argv[argv.index("--") + 1:] if "--" in argv else []
    args = parser.parse_args(argv[:argv.index("--")] if "--" in argv else argv)
    if args.cmd == "render":
        render(args.dir, args.out)
        return 0
    if not command:
        parser.error("record: give the command after --")
    if (args.source is None) != (args.kind == "text"):
        parser.error(f"record: --from is required for --kind {args.kind} and not allowed for "
                     f"--kind text (got --from {args.source})")
    meta = start(command)
    try:
        return _record(args, command, meta)
    except subprocess.CalledProcessError as e:
        print(f"results.py record {args.name}: the command exited {e.returncode}, no record "
              f"written: {shlex.join(command)}", file=sys.stderr)
        return 1


def _record(args: argparse.Namespace, command: list[str], meta: dict) -> int:
    if args.kind == "text":
        write_record(args.dir / f"{args.name}.json", "text",
                     {"stdout": run_capturing(command)}, meta)
        return 0
    if args.source.exists():
        args.source.unlink()          # never keep a previous run's output
    subprocess.run(command, check=True)
    data = json.loads(args.source.read_text())
    # the per-route / per-scene detail stays out
    if args.kind == "closedloop":              # closedloop.json: {planner: {summary, routes}}
        data = {"summary": {name: v["summary"] for name, v in data.items()}}
    if args.kind == "openloop":                # openloop.json: {summary: {planner: ...}, ...}
        data = {"summary": data["summary"]}
    if args.kind == "gbench":
        data = {"benchmarks": data["benchmarks"]}
    if args.kind == "demo":
        data = {k: data[k] for k in ("route", "model", "closed_loop", "plans", "status_counts",
                                     "driver_counts", "plans_scored", "pdm", "navigation")
                if k in data}
        data["closed_loop"] = {k: data["closed_loop"][k] for k in ("driving_score", "completion")}
    write_record(args.dir / f"{args.name}.json", args.kind, data, meta)
    return 0


if __name__ == "__main__":
    sys.exit(main())
