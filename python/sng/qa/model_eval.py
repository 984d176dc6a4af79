"""A QA model's answers and plans on a world dataset split, from its exported file alone:

    python -m sng.qa.model_eval --model runs/qa/sng_vla_tiny_qa.pt --data DATA --qa QA \\
        --split test [--max-samples N] [--types plan,decision] [--baseline NOQA.pt] --out DIR

For each sample (spread over the split) and question type with a QA line: the prompt (the
line's question, navigation preamble removed, ``model_text.prompt_text``) and greedy generation
through the file's ``qa_prefill`` / ``qa_step`` (``sng_vla.generate_answer``, the loop the C++
runtime runs), the ids decoded with the C++ ``TokenEncoder::Decode``; the answers are scored by
reading them back into facts (``evaluate.evaluate_file``, never string equality). Planning: the
trajectory-only forward (the runtime's contract) and the waypoint pass after the generated plan
answer (``qa_plan``), both against the expert (``sng.training.metrics``). Writes
``DIR/answers.jsonl``, ``DIR/qa_eval.json`` and ``DIR/example_NN.png`` (front camera with both
plans, bird's-eye view, the answers).
"""

from __future__ import annotations

import argparse
import json
import textwrap
from collections import defaultdict
from pathlib import Path

import cv2
import numpy as np
import torch
from matplotlib.figure import Figure
from torch.utils.data import default_collate

from sng._features import TokenEncoder
from sng.eval.report import bev_axes
from sng.eval.scene import Scene
from sng.log.video import camera_for, draw_path
from sng.models import ModelConfig, input_names
from sng.models.sng_vla import generate_answer
from sng.qa import phrases as P
from sng.qa.evaluate import evaluate_file
from sng.qa.model_text import TextEncoder, prompt_text
from sng.training import metrics
from sng.training.data import spread_indices
from sng.training.export import read_extra_files
from sng.training.world_data import FeatureTransform
from sng.world.dataset import SampleDataset, load_manifest


class QaModelFile:
    """An exported QA-capable SNG-VLA file with what it carries (config, token table)."""

    def __init__(self, path: str | Path, threads: int = 1) -> None:
        torch.set_num_threads(threads)
        self.meta, self.table = read_extra_files(path)
        if "qa" not in self.meta:
            raise ValueError(f"model {path}: metadata has no 'qa' block (not a QA-capable "
                             "export; train with model.qa: true)")
        self.cfg = ModelConfig.from_dict(self.meta["config"])
        self.module = torch.jit.load(str(path)).eval()
        self.transform = FeatureTransform(self.cfg, self.table, False)
        self.text = TextEncoder(self.table)
        self.decoder = TokenEncoder.FromJson(json.dumps(self.table))
        self.max_prompt = int(self.meta["qa"]["max_prompt_tokens"])
        self.max_answer = int(self.meta["qa"]["max_answer_tokens"])

    def features(self, samples: list) -> dict[str, torch.Tensor]:
        return default_collate([self.transform(s) for s in samples])

    def inputs(self, batch: dict[str, torch.Tensor]) -> list[torch.Tensor]:
        return [batch[k] for k in input_names(self.cfg)]

    def prompt_ids(self, prompts: list[str]) -> tuple[torch.Tensor, torch.Tensor]:
        """(B, T) ids of ``[bos] prompt [eos] [bos]`` padded right, and their validity."""
        rows = [self.text(p, self.max_prompt) + [int(self.table["bos"])] for p in prompts]
        return self._pad(rows)

    def _pad(self, rows: list[list[int]]) -> tuple[torch.Tensor, torch.Tensor]:
        """(B, T) id rows padded right with [pad], and their validity."""
        t = max(len(r) for r in rows)
        ids = torch.full((len(rows), t), int(self.table["pad"]), dtype=torch.int64)
        valid = torch.zeros(len(rows), t, dtype=torch.bool)
        for i, r in enumerate(rows):
            ids[i, :len(r)] = torch.tensor(r)
            valid[i, :len(r)] = True
        return ids, valid

    def decode(self, ids: list[int]) -> tuple[str, bool]:
        """(text, whole): the answer's text; on an id that is no word ([unk], [bos], [pad]), the
        text before it and False."""
        for n in range(len(ids), -1, -1):
            try:
                return self.decoder.Decode(ids[:n]), n == len(ids)
            except ValueError:
                continue
        return "", False

    @torch.no_grad()
    def answer(self, batch: dict[str, torch.Tensor], prompts: list[str]
               ) -> tuple[list[str], list[list[int]], list[bool]]:
        """Greedy answers: texts, answer ids (without eos) and whether each decoded whole."""
        ids, valid = self.prompt_ids(prompts)
        out, lengths = generate_answer(self.module, ids, valid, self.inputs(batch),
                                       int(self.table["eos"]), int(self.table["pad"]),
                                       self.max_answer - 1)
        texts, answers, whole = [], [], []
        for row, n in zip(out.tolist(), lengths.tolist()):
            text, ok = self.decode(row[:n])
            texts.append(text)
            answers.append(row[:n])
            whole.append(ok)
        return texts, answers, whole

    @torch.no_grad()
    def plan_after(self, batch: dict[str, torch.Tensor], prompts: list[str],
                   answers: list[list[int]]) -> torch.Tensor:
        """The waypoint pass after ``[bos] prompt [eos] [bos] answer [eos]`` (B, 8, 3)."""
        ids, valid = self.prompt_ids(prompts)
        rows = [ids[i, :int(valid[i].sum())].tolist() + a + [int(self.table["eos"])]
                for i, a in enumerate(answers)]
        text, tv = self._pad(rows)
        return self.module.qa_plan(text, tv, *self.inputs(batch))


class PlanFile:
    """Any exported planner file (QA-capable or not): its forward on the samples' features."""

    def __init__(self, path: str | Path) -> None:
        self.meta, self.table = read_extra_files(path)
        self.cfg = ModelConfig.from_dict(self.meta["config"])
        self.module = torch.jit.load(str(path)).eval()
        self.transform = FeatureTransform(self.cfg, self.table, False)

    @torch.no_grad()
    def plan(self, samples: list) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        batch = default_collate([self.transform(s) for s in samples])
        return self.module(*[batch[k] for k in input_names(self.cfg)]), batch


def _qa_lines(qa_root: Path, split: str) -> dict[tuple[str, int], dict[str, dict]]:
    manifest = json.loads((qa_root / "manifest.json").read_text())
    lines: dict[tuple[str, int], dict[str, dict]] = defaultdict(dict)
    for e in manifest["shards"]:
        if e["split"] != split:
            continue
        with open(qa_root / e["path"]) as f:
            for line in f:
                r = json.loads(line)
                lines[(e["source"], int(r["sample"]))][r["type"]] = r
    return lines


def evaluate_model(model_path: str | Path, data: str | Path, qa_root: str | Path, split: str,
                   out: str | Path, max_samples: int = 0, types: tuple[str, ...] | None = None,
                   batch_size: int = 16, examples: int = 6, threads: int = 1,
                   baseline: str | Path | None = None) -> dict:
    """``baseline``: an exported file of the same planner trained without QA; its forward is
    scored on the same samples (``planning.baseline_forward``)."""
    data, qa_root, out = Path(data), Path(qa_root), Path(out)
    out.mkdir(parents=True, exist_ok=True)
    model = QaModelFile(model_path, threads)
    types = tuple(types or P.QUESTION_TYPES)
    ds = SampleDataset(data, split)
    sources = [s["path"] for s in load_manifest(data)["shards"] if s["split"] == split]
    lines = _qa_lines(qa_root, split)
    keys = []                                   # (dataset index, source, sample in shard)
    for j in spread_indices(len(ds), max_samples).tolist():
        k = int(np.searchsorted(ds._cum, j, side="right") - 1)
        keys.append((j, sources[k], j - ds._cum[k]))
    answers, picks = [], []
    base = PlanFile(baseline) if baseline else None
    sums = {"plain": {}, "after_plan_answer": {}, "baseline_forward": {}}
    counts = {"plain": 0, "after_plan_answer": 0, "baseline_forward": 0}
    undecodable = defaultdict(int)
    for a in range(0, len(keys), batch_size):
        chunk = keys[a:a + batch_size]
        samples = [ds[j] for j, _, _ in chunk]
        batch = model.features(samples)
        with torch.no_grad():
            plain = model.module(*model.inputs(batch))
        by_type: dict[str, list[str]] = {}
        for qtype in types:
            rows = [i for i, (_, src, n) in enumerate(chunk) if qtype in lines[(src, n)]]
            if not rows:
                continue
            sub = {k: v[rows] for k, v in batch.items()}
            prompts = [prompt_text(lines[(chunk[i][1], chunk[i][2])][qtype]["question"],
                                   lines[(chunk[i][1], chunk[i][2])][qtype]["tbt_text"])
                       for i in rows]
            texts, ids, whole = model.answer(sub, prompts)
            for i, t, ok in zip(rows, texts, whole):
                answers.append({"id": lines[(chunk[i][1], chunk[i][2])][qtype]["id"],
                                "type": qtype, "answer": t})
                undecodable[qtype] += not ok
            by_type[qtype] = [""] * len(chunk)
            for i, t in zip(rows, texts):
                by_type[qtype][i] = t
            if qtype == "plan":
                after = model.plan_after(sub, prompts, ids)
                for k, v in metrics.summarize(after, {key: sub[key] for key in (
                        "future", "route_ego", "junction")}).items():
                    sums["after_plan_answer"][k] = sums["after_plan_answer"].get(k, 0.0) + float(
                        v.sum())
                counts["after_plan_answer"] += len(rows)
                for i, r in enumerate(rows):
                    by_type.setdefault("_after", [None] * len(chunk))[r] = after[i].numpy()
        for k, v in metrics.summarize(plain, {key: batch[key] for key in (
                "future", "route_ego", "junction")}).items():
            sums["plain"][k] = sums["plain"].get(k, 0.0) + float(v.sum())
        counts["plain"] += len(chunk)
        if base is not None:
            bplan, bbatch = base.plan(samples)
            for k, v in metrics.summarize(bplan, {key: bbatch[key] for key in (
                    "future", "route_ego", "junction")}).items():
                sums["baseline_forward"][k] = sums["baseline_forward"].get(k, 0.0) + float(
                    v.sum())
            counts["baseline_forward"] += len(chunk)
        for i, s in enumerate(samples):
            if len(picks) < examples and (a + i) % max(1, len(keys) // max(examples, 1)) == 0:
                picks.append((s, plain[i].numpy(), (by_type.get("_after") or [None] * 99)[i],
                              {t: by_type[t][i] for t in by_type if not t.startswith("_")}))
    path = out / "answers.jsonl"
    path.write_text("".join(json.dumps(r) + "\n" for r in answers))
    scores = evaluate_file(data, path)
    result = {"model": str(model_path), "data": str(data), "qa": str(qa_root), "split": split,
              "samples": len(keys), "answers": len(answers),
              "undecodable_by_type": dict(undecodable), "by_type": scores["by_type"],
              "planning": {k: metrics.finalize(sums[k], counts[k]) if counts[k] else {}
                           for k in sums}}
    (out / "qa_eval.json").write_text(json.dumps(result, indent=1))
    for n, (s, p0, p1, texts) in enumerate(picks):
        render_example(out / f"example_{n:02d}.png", s, p0, p1, texts)
    return result


def render_example(path: Path, sample, plan: np.ndarray, plan_after: np.ndarray | None,
                   texts: dict[str, str]) -> None:
    """Front camera with the plans (red: trajectory-only, orange: after the plan answer, black:
    expert), bird's-eye view, and the answers."""
    img = cv2.cvtColor(cv2.imdecode(np.frombuffer(sample.image_front, np.uint8),
                                    cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
    cam = camera_for(img, None)
    draw_path(img, cam, np.asarray(sample.future)[:, :2], (0, 0, 0))
    if plan_after is not None:
        draw_path(img, cam, plan_after[:, :2], (255, 150, 0))
    draw_path(img, cam, plan[:, :2], (230, 0, 0))
    fig = Figure(figsize=(13, 6.5))
    ax0 = fig.add_axes([0.01, 0.45, 0.55, 0.53])
    ax0.imshow(img)
    ax0.axis("off")
    ax0.set_title(f"{sample.scene_id} t={sample.t:.1f} s  (red plan, orange after the plan "
                  "answer, black expert)", fontsize=8)
    ax1 = fig.add_axes([0.60, 0.45, 0.38, 0.53])
    bev_axes(ax1, Scene.from_sample(sample), plan, plan_after, "bird's-eye view", 40.0)
    ax2 = fig.add_axes([0.01, 0.0, 0.98, 0.43])
    ax2.axis("off")
    body = "\n".join(textwrap.fill(f"[{t}] {a}", 170) for t, a in texts.items())
    ax2.text(0.0, 1.0, body, va="top", ha="left", fontsize=7.5, family="monospace")
    fig.savefig(path, dpi=80)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--model", required=True, help="exported QA-capable file (.pt)")
    p.add_argument("--data", required=True, help="world dataset folder")
    p.add_argument("--qa", required=True, help="its QA folder (sng-qa generate --out)")
    p.add_argument("--split", default="test", help="dataset split (default %(default)s)")
    p.add_argument("--max-samples", type=int, default=0,
                   help="samples spread over the split; 0 = all (default 0)")
    p.add_argument("--types", default=",".join(P.QUESTION_TYPES),
                   help="comma-separated question types (default: all, %(default)s)")
    p.add_argument("--batch-size", type=int, default=16,
                   help="samples per forward pass (default %(default)s)")
    p.add_argument("--examples", type=int, default=6,
                   help="example pictures written, example_NN.png (default 6)")
    p.add_argument("--threads", type=int, default=1, help="torch CPU threads (default %(default)s)")
    p.add_argument("--baseline", help="exported file of the same planner without QA: its "
                   "planning on the same samples")
    p.add_argument("--out", required=True,
                   help="output folder: answers.jsonl, qa_eval.json, example_NN.png")
    a = p.parse_args(argv)
    r = evaluate_model(a.model, a.data, a.qa, a.split, a.out, a.max_samples,
                       tuple(t for t in a.types.split(",") if t), a.batch_size, a.examples,
                       a.threads, a.baseline)
    for t, s in r["by_type"].items():
        print(f"{t:11s} answers {s['answers']:5d}  answer accuracy {s['answer_accuracy']:.3f}  "
              f"fact precision {s['fact_precision']:.3f}  language {s['language_pass']:.3f}")
    for k, m in r["planning"].items():
        if m:
            print(f"plan {k:18s} l2 {m['l2_mean']:.3f} m  wrong-branch {m['wrong_branch_rate']:.3f}"
                  f"  left-route {m['left_route']:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
