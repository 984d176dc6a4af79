"""models/README.md's tables, rendered from the models' evaluation JSON (`sng-eval models-table`).

The README keeps its prose; each table sits between two markers that name its block,
    <!-- BEGIN GENERATED models-table:NAME -->  ...  <!-- END GENERATED models-table:NAME -->
and is replaced by the block's rendering. Blocks (sources relative to the models folder):
- files: every `<name>.pt` with its `<name>.json` (metadata): architecture, navigation input,
  parameters (counted in the file), size, training data hash and steps;
- results: `<name>.json` "evaluation" (sng.training.evaluate per split): L2, the training proxy's
  and the evaluation's wrong-branch rate, route adherence, responsiveness to a mirrored navigation;
- ablations: the same for `ablations/*.json`;
- unseen_junctions: `unseen_junctions/*.json` (sng.training.evaluate on unseen junction maps),
  with success by maneuver;
- junction_benchmark: `junction_benchmark/junctions.json` (sng-eval junctions): values with
  cluster-bootstrap intervals, responsiveness variants, paired differences.
A block whose sources are missing renders as a line saying so. Numbers come only from the JSON.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

from sng.eval.junctions import (
    comparison_table,
    navigation_table,
    responsiveness_table,
    summary_line,
)

BLOCKS = ("files", "results", "ablations", "unseen_junctions", "junction_benchmark")
_MARK = re.compile(r"(<!-- BEGIN GENERATED models-table:(\w+) -->\n)(.*?)"
                   r"(<!-- END GENERATED models-table:\2 -->)", re.DOTALL)


def _num(x, digits: int = 3) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return f"{x:.{digits}f}"


def _load(path: Path) -> dict:
    # NaN is written by sng.training.evaluate (json.dumps' default); json.loads reads it
    return json.loads(path.read_text())


def _short(h: str | None) -> str:
    return h[:19] + "..." if h else "-"


def _parameters(pt: Path) -> int | None:
    try:
        import torch
    except ImportError:
        return None
    module = torch.jit.load(str(pt), map_location="cpu")
    return int(sum(p.numel() for p in module.parameters()))


def files_table(models_dir: Path) -> str:
    rows = [("| file | architecture | navigation input | parameters | size | training data "
            "(manifest) | steps |"), "|---|---|---|---|---|---|---|"]
    for pt in sorted(models_dir.glob("*.pt")):
        meta_path = pt.with_suffix(".json")
        if not meta_path.is_file():
            continue
        meta = _load(meta_path)
        cfg = meta.get("config", {})
        n = _parameters(pt)
        params = f"{n / 1e6:.2f} M" if n is not None else "-"
        rows.append(f"| `{pt.name}` | {cfg.get('arch', '-')} | {meta.get('navigation', '-')} | "
                    f"{params} | {pt.stat().st_size / 1e6:.1f} MB | "
                    f"{_short(meta.get('training_data_hash'))} | "
                    f"{meta.get('training_step', '-')} |")
    return "\n".join(rows) + "\n"


EVAL_HEAD = ("| split | model | L2 mean | L2 @1 s | L2 @2 s | L2 @4 s | proxy WB (n) | eval WB (n) "
             "| route adherence | mirror follows / gain (n) |")


def eval_row(split: str, name: str, e: dict) -> str:
    nav = e.get("navigation", {})
    resp = (e.get("responsiveness") or {}).get("mirror")
    mirror = (f"{_num(resp['follows'], 2)} / {_num(resp['gain'], 2)} ({resp['n']})"
              if resp and resp.get("n") else "-")
    proxy = (f"{_num(e.get('wrong_branch_rate'))} ({int(e['junction_samples'])})"
             if e.get("junction_samples") else "- (0)")
    wb = (f"{_num(nav.get('wrong_branch_rate'))} ({nav['branches_decided']})"
          if nav.get("branches_decided") else "- (0)")
    return (f"| {split} | {name} | {_num(e.get('l2_mean'))} | {_num(e.get('l2_1s'))} | "
            f"{_num(e.get('l2_2s'))} | {_num(e.get('l2_4s'))} | {proxy} | {wb} | "
            f"{_num(nav.get('route_adherence'))} | {mirror} |")


def _eval_sources(files: list[Path]) -> str:
    roots = sorted({str(e.get("data_root")) + (f" ({_short(e['data_hash'])})"
                                                if e.get("data_hash") else "")
                    for f in files for e in _load(f).get("evaluation", {}).values()})
    return "Evaluated on: " + "; ".join(roots) + "." if roots else ""


def results_table(files: list[Path]) -> str:
    if not files:
        return "(no model JSON found)\n"
    rows = [EVAL_HEAD, "|---|---|---|---|---|---|---|---|---|---|"]
    evals = {f: _load(f).get("evaluation", {}) for f in files}
    splits = sorted({s for e in evals.values() for s in e},
                    key=lambda s: (["val", "test", "train"] + [s]).index(s))
    for split in splits:
        for f, e in evals.items():
            if split in e:
                rows.append(eval_row(split, _load(f).get("name", f.stem), e[split]))
    return "\n".join(rows) + "\n\n" + _eval_sources(files) + "\n"


def unseen_table(files: list[Path]) -> str:
    if not files:
        return "(no JSON in unseen_junctions/)\n"
    evals = {f.stem: _load(f) for f in files}
    mans = sorted({m for e in evals.values()
                   for m in e.get("navigation", {}).get("success_by_maneuver", {})})
    head = ("| model | L2 mean | L2 @1 s | L2 @2 s | L2 @4 s | eval WB (n decided) | "
            "route adherence | " + " | ".join(f"success: {m}" for m in mans)
            + " | mirror follows / gain (n) |")
    rows = [head, "|" + "---|" * (8 + len(mans))]
    for name, e in evals.items():
        nav = e.get("navigation", {})
        by = nav.get("success_by_maneuver", {})
        resp = (e.get("responsiveness") or {}).get("mirror")
        mirror = (f"{_num(resp['follows'], 2)} / {_num(resp['gain'], 2)} ({resp['n']})"
                  if resp and resp.get("n") else "-")
        rows.append(f"| {e.get('model', name)} | {_num(e.get('l2_mean'))} | "
                    f"{_num(e.get('l2_1s'))} | {_num(e.get('l2_2s'))} | {_num(e.get('l2_4s'))} | "
                    f"{_num(nav.get('wrong_branch_rate'))} ({nav.get('branches_decided', 0)}) | "
                    f"{_num(nav.get('route_adherence'))} | "
                    + " | ".join(_num(by[m]["success_rate"]) if m in by else "-" for m in mans)
                    + f" | {mirror} |")
    roots = sorted({str(e.get("data_root")) for e in evals.values()})
    return "\n".join(rows) + "\n\nEvaluated on: " + "; ".join(roots) + ".\n"


def junction_table(path: Path) -> str:
    if not path.is_file():
        return f"(no {path.parent.name}/{path.name}: run sng-eval junctions)\n"
    report = _load(path)
    parts = [summary_line(report), "", navigation_table(report),
             "Responsiveness (follows / gain; n = samples where the counterfactual is clear):\n",
             responsiveness_table(report)]
    if report.get("comparisons"):
        parts += ["Paired differences (a - b, same cluster draws):\n", comparison_table(report)]
    return "\n".join(parts)


def render_blocks(models_dir: Path) -> dict[str, str]:
    models_dir = Path(models_dir)
    shipped = [pt.with_suffix(".json") for pt in sorted(models_dir.glob("*.pt"))
               if pt.with_suffix(".json").is_file()]
    return {
        "files": files_table(models_dir),
        "results": results_table(shipped),
        "ablations": results_table(sorted((models_dir / "ablations").glob("*.json"))),
        "unseen_junctions": unseen_table(sorted((models_dir / "unseen_junctions").glob("*.json"))),
        "junction_benchmark": junction_table(models_dir / "junction_benchmark" / "junctions.json"),
    }


def render_readme(text: str, blocks: dict[str, str]) -> str:
    """The README text with every marked block replaced; unknown block names are an error."""
    def sub(m: re.Match) -> str:
        name = m.group(2)
        if name not in blocks:
            raise ValueError(f"README block {name!r}: unknown; known: {sorted(blocks)}")
        return m.group(1) + blocks[name] + m.group(4)

    return _MARK.sub(sub, text)


def update_readme(models_dir: Path, check: bool = False) -> bool:
    """Rewrite models_dir/README.md's generated blocks; True if they changed (with check: the
    file is left as it is)."""
    readme = Path(models_dir) / "README.md"
    if not readme.is_file():
        raise ValueError(f"{readme} does not exist")
    text = readme.read_text()
    if not _MARK.search(text):
        raise ValueError(f"{readme}: no '<!-- BEGIN GENERATED models-table:NAME -->' block")
    new = render_readme(text, render_blocks(Path(models_dir)))
    if new != text and not check:
        readme.write_text(new)
    return new != text
