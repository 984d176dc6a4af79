"""``sng-qa generate``: QA pairs for every sample of a world dataset, validated, written beside
its shards, resumable.

Layout (``OUT`` = ``DATA/qa`` unless ``--out`` is given, e.g. for a dataset one may not write
into)::

    OUT/manifest.json               the QA manifest (written atomically after every shard)
    OUT/token_table.json            the word-level table of the ids (phrases.token_table())
    OUT/<split>/shard-NNNNN.qa.jsonl              kept pairs, one JSON object a line
    OUT/<split>/shard-NNNNN.rejected.jsonl        rejected answers with the failed steps
    OUT/report.md, OUT/timing.json  counts per split / type / step; wall time and load

The dataset's own manifest is never touched (its hash keys training caches); the QA manifest
records it (``dataset.manifest_sha256``) and each source shard's sha256. A line of a QA file::

    {"id": "train/shard-00003.sng:17:plan", "sample": 17, "scene_id": ..., "t": ..., "split": ...,
     "type": "plan", "question": ..., "answer": ..., "tbt_text": ...,
     "question_ids": [...], "answer_ids": [...], "labels": {...}, "refined": false}

``*_ids`` are the text-rule token ids of the text under ``token_table.json`` ([bos] ... [eos], no
padding); ``sample`` indexes the source shard (``ShardReader(DATA / source)[sample]``); ``labels``
the grounded decision labels of the sample (facts, for statistics). Resuming: a shard is done
when the manifest lists it with the same source sha256 and its file has the recorded sha256;
otherwise it is (re)done from the start, written as ``.partial`` and renamed when complete. A
manifest made with other settings (annotator, seed, question types, dataset) is refused, naming
the field, unless ``force``.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tqdm import tqdm

from sng.models.tokenizer import TableEncoder
from sng.qa import phrases as P
from sng.qa.facts import FactExtractor
from sng.qa.grounded import GroundedAnnotator, decide
from sng.qa.validate import STEPS, validate
from sng.world.dataset import load_manifest
from sng.world.shards import ShardReader

FORMAT_VERSION = 1
BATCH = 32                       # [samples] handed to the annotator at once (openai: in flight)


def _sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + f".{os.getpid()}.tmp")
    with open(tmp, "w") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def qa_path(source: str) -> str:
    """``train/shard-00003.sng`` -> ``train/shard-00003.qa.jsonl``."""
    return str(Path(source).with_suffix("")) + ".qa.jsonl"


def rejected_path(source: str) -> str:
    return str(Path(source).with_suffix("")) + ".rejected.jsonl"


@dataclass
class AnnotatorSpec:
    """What builds the annotator (in a worker process too)."""
    name: str = "grounded"                 # grounded | openai
    seed: int = 0
    question_types: tuple[str, ...] = P.QUESTION_TYPES
    openai: dict = field(default_factory=dict)   # ChatSettings fields

    def build(self) -> Any:
        if self.name == "grounded":
            return GroundedAnnotator(self.seed, self.question_types)
        if self.name == "openai":
            from sng.qa.openai_api import ChatSettings
            from sng.qa.staged import StagedAnnotator
            return StagedAnnotator(ChatSettings(**self.openai), self.seed, self.question_types)
        raise ValueError(f"annotator: unknown {self.name!r}; known: grounded, openai")

    def settings(self) -> dict:
        return self.build().settings() if self.name == "grounded" else {
            "name": self.name, "seed": self.seed, "question_types": list(self.question_types),
            "openai": {k: v for k, v in self.openai.items() if k != "cache_dir"}}


def annotate_shard(data: Path, out: Path, shard: dict, spec: AnnotatorSpec, table: dict,
                   progress: Any = None) -> dict:
    """Writes the shard's QA file and rejects; returns its manifest entry."""
    source = shard["path"]
    reader = ShardReader(data / source)
    annotator = spec.build()
    fx = FactExtractor()
    enc = TableEncoder(table)
    target, rejects = out / qa_path(source), out / rejected_path(source)
    target.parent.mkdir(parents=True, exist_ok=True)
    partial = target.with_name(target.name + ".partial")
    rej_partial = rejects.with_name(rejects.name + ".partial")
    kept: Counter = Counter()
    failed: Counter = Counter()          # answers failing each step (an answer may fail several)
    first: Counter = Counter()           # answers by their first failing step (exclusive)
    pairs = refined = errors = 0

    def ids(text: str) -> list[int]:
        i, m = enc.encode(text)
        return i[:sum(m)]

    with open(partial, "w") as fq, open(rej_partial, "w") as fr:
        for start in range(0, len(reader), BATCH):
            batch = []
            for i in range(start, min(start + BATCH, len(reader))):
                sample = reader[i]
                batch.append((f"{source}:{i}", fx(sample), sample, i))
            rows = annotator.annotate_batch([(k, f, s) for k, f, s, _ in batch])
            for (key, f, sample, i), answers in zip(batch, rows):
                labels = decide(f)
                for qtype, question, answer, error in answers:
                    pairs += 1
                    base = {"id": f"{key}:{qtype}", "sample": i, "scene_id": sample.scene_id,
                            "t": float(sample.t), "split": shard["split"], "type": qtype}
                    if answer is None:
                        errors += 1
                        first["annotator_error"] += 1
                        fr.write(json.dumps({**base, "error": error}) + "\n")
                        continue
                    v = validate(answer, qtype, f)
                    refined += v.refined
                    if not v.ok:
                        for s in v.failed:
                            failed[s] += 1
                        first[v.first_failed] += 1
                        fr.write(json.dumps({**base, "answer": answer, "refined_text": v.text,
                                             "failed": v.failed,
                                             "reasons": {s: v.reasons[s][:3] for s in v.failed}})
                                 + "\n")
                        continue
                    kept[qtype] += 1
                    fq.write(json.dumps({
                        **base, "question": question, "answer": v.text, "tbt_text": f.nav.text,
                        "question_ids": ids(question), "answer_ids": ids(v.text),
                        "labels": {k: labels[k] for k in ("long", "cause", "lat")},
                        "refined": v.refined}) + "\n")
                if progress is not None:
                    progress(1)
        fq.flush()
        os.fsync(fq.fileno())
    os.replace(rej_partial, rejects)
    os.replace(partial, target)
    return {"path": qa_path(source), "source": source, "source_sha256": shard.get("sha256"),
            "split": shard["split"], "samples": len(reader), "pairs": pairs,
            "kept": sum(kept.values()), "kept_by_type": dict(sorted(kept.items())),
            "rejected": pairs - sum(kept.values()),
            "rejected_by_step": {s: failed[s] for s in STEPS},
            "rejected_first_step": {s: first[s] for s in (*STEPS, "annotator_error")},
            "refined": refined, "annotator_errors": errors,
            "rejected_path": rejected_path(source), "sha256": _sha256_file(target)}


def _totals(entries: list[dict]) -> dict:
    t: dict[str, Any] = {"samples": 0, "pairs": 0, "kept": 0, "rejected": 0, "refined": 0,
                         "annotator_errors": 0, "kept_by_type": Counter(),
                         "rejected_by_step": Counter(), "rejected_first_step": Counter()}
    for e in entries:
        for k in ("samples", "pairs", "kept", "rejected", "refined", "annotator_errors"):
            t[k] += e[k]
        for k in ("kept_by_type", "rejected_by_step", "rejected_first_step"):
            t[k].update(e[k])
    for k in ("kept_by_type", "rejected_by_step", "rejected_first_step"):
        t[k] = dict(sorted(t[k].items()))
    return t


def _report(manifest: dict) -> str:
    lines = ["# SNG-QA generation report", "",
             f"Dataset `{manifest['dataset']['path']}`, annotator "
             f"`{manifest['annotator']['name']}` (seed {manifest['annotator']['seed']}).", "",
             "| split | samples | pairs | kept | rejected | accuracy | consistency | language "
             "| annotator error | refined |", "|---|---|---|---|---|---|---|---|---|---|"]
    by_split: dict[str, list[dict]] = {}
    for e in manifest["shards"]:
        by_split.setdefault(e["split"], []).append(e)
    for split, entries in [*sorted(by_split.items()), ("all", manifest["shards"])]:
        t = _totals(entries)
        r = t["rejected_by_step"]
        lines.append(f"| {split} | {t['samples']} | {t['pairs']} | {t['kept']} | "
                     f"{t['rejected']} | {r.get('accuracy', 0)} | {r.get('consistency', 0)} | "
                     f"{r.get('language', 0)} | {t['annotator_errors']} | {t['refined']} |")
    t = manifest["totals"]
    lines += ["", "Rejections per step count every answer that fails the step (one answer can "
              "fail several); by first failing step (accuracy, consistency, language): "
              f"{t['rejected_first_step']}.", "", "| type | kept |", "|---|---|"]
    lines += [f"| {k} | {v} |" for k, v in t["kept_by_type"].items()]
    return "\n".join(lines) + "\n"


def generate(data: str | Path, out: str | Path | None = None, spec: AnnotatorSpec | None = None,
             splits: tuple[str, ...] = ("train", "val", "test"), workers: int = 1,
             limit_shards: int = 0, force: bool = False, progress: bool = True) -> dict:
    """QA pairs for the dataset at ``data``; returns the QA manifest (see module docstring)."""
    data = Path(data)
    ds = load_manifest(data)
    out = Path(out) if out else data / "qa"
    spec = spec or AnnotatorSpec()
    if workers < 1:
        raise ValueError(f"workers: {workers} must be >= 1")
    out.mkdir(parents=True, exist_ok=True)
    table = P.token_table()
    table_text = json.dumps(table, sort_keys=True)
    settings = spec.settings()
    dataset = {"path": str(data.resolve()),
               "manifest_sha256": _sha256_file(data / "manifest.json")}
    mpath = out / "manifest.json"
    manifest: dict[str, Any] = {"format_version": FORMAT_VERSION, "dataset": dataset,
                                "annotator": settings, "question_types": list(spec.question_types),
                                "token_table": "token_table.json",
                                "token_table_sha256": hashlib.sha256(
                                    table_text.encode()).hexdigest(),
                                "pre_tokenizer": table["pre_tokenizer"], "shards": []}
    if mpath.is_file() and not force:
        old = json.loads(mpath.read_text())
        for key in ("format_version", "dataset", "annotator", "token_table_sha256"):
            if old.get(key) != manifest[key]:
                raise ValueError(f"{mpath}: {key} is {old.get(key)!r}, this run has "
                                 f"{manifest[key]!r}; use another --out, or --force to start "
                                 "again")
        manifest["shards"] = old.get("shards", [])
    _write_atomic(out / "token_table.json", table_text)

    done = {}
    for e in manifest["shards"]:
        f = out / e["path"]
        if f.is_file() and _sha256_file(f) == e["sha256"]:
            done[e["source"]] = e
    todo = [s for s in ds["shards"] if s["split"] in splits
            and not (s["path"] in done and done[s["path"]]["source_sha256"] == s.get("sha256"))]
    if limit_shards:
        todo = todo[:limit_shards]
    manifest["shards"] = [e for e in manifest["shards"] if e["source"] in done]

    def save() -> None:
        manifest["shards"].sort(key=lambda e: e["source"])
        manifest["totals"] = _totals(manifest["shards"])
        _write_atomic(mpath, json.dumps(manifest, indent=1))

    save()
    t0 = time.time()
    total = sum(s.get("samples", 0) for s in todo)
    bar = None
    if progress:
        bar = tqdm(total=total, unit="sample", desc="sng-qa generate", smoothing=0.05)
    if workers == 1 or len(todo) <= 1:
        for s in todo:
            entry = annotate_shard(data, out, s, spec, table,
                                   progress=bar.update if bar is not None else None)
            manifest["shards"].append(entry)
            save()
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futs = {pool.submit(annotate_shard, data, out, s, spec, table): s for s in todo}
            for fut in as_completed(futs):
                entry = fut.result()
                manifest["shards"].append(entry)
                save()
                if bar is not None:
                    bar.update(entry["samples"])
    if bar is not None:
        bar.close()
    wall = time.time() - t0
    new_pairs = sum(e["kept"] for e in manifest["shards"] if e["source"] in
                    {s["path"] for s in todo})
    _write_atomic(out / "timing.json", json.dumps({
        "wall_s": wall, "shards_done_now": len(todo), "kept_pairs_done_now": new_pairs,
        "kept_pairs_per_min": 60.0 * new_pairs / wall if wall > 0 else None, "workers": workers,
        "load_average": os.getloadavg(), "cpus": os.cpu_count()}, indent=1))
    _write_atomic(out / "report.md", _report(manifest))
    return manifest
