"""``sng-qa generate`` on a small SUMO world: files, manifest, token ids, determinism, resuming
after a failure, refused settings; ``evaluate`` and the command line."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from qa_scenes import SCENES, make_sample, tiny_world

from sng.models.tokenizer import detokenize
from sng.qa import generate as gen
from sng.qa import phrases as P
from sng.qa.evaluate import score_answer
from sng.qa.facts import FactExtractor
from sng.qa.generate import AnnotatorSpec, generate

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def world(tmp_path_factory) -> Path:
    return tiny_world(tmp_path_factory)


@pytest.fixture(scope="module")
def qa(world, tmp_path_factory) -> tuple[Path, dict]:
    out = tmp_path_factory.mktemp("qa") / "qa"
    return out, generate(world, out, progress=False)


def _lines(path: Path) -> list[dict]:
    return [json.loads(x) for x in path.read_text().splitlines()]


def test_files_manifest_and_counts(world, qa) -> None:
    out, m = qa
    ds = json.loads((world / "manifest.json").read_text())
    assert m["format_version"] == 1 and m["question_types"] == list(P.QUESTION_TYPES)
    assert m["dataset"]["manifest_sha256"] == gen._sha256_file(world / "manifest.json")
    assert [e["source"] for e in m["shards"]] == sorted(s["path"] for s in ds["shards"])
    t = m["totals"]
    assert t["samples"] == ds["samples"] and t["pairs"] == 5 * ds["samples"]
    assert t["kept"] + t["rejected"] == t["pairs"] and t["kept"] >= 0.99 * t["pairs"]
    assert set(t["rejected_by_step"]) == {"accuracy", "consistency", "language"}
    for e in m["shards"]:
        rows = _lines(out / e["path"])
        assert len(rows) == e["kept"] and gen._sha256_file(out / e["path"]) == e["sha256"]
        assert (out / e["rejected_path"]).is_file()
        src = next(s for s in ds["shards"] if s["path"] == e["source"])
        assert e["source_sha256"] == src["sha256"] and e["samples"] == src["samples"]
    assert json.loads((out / "manifest.json").read_text()) == json.loads(json.dumps(m))
    assert "| all |" in (out / "report.md").read_text()
    timing = json.loads((out / "timing.json").read_text())
    assert timing["kept_pairs_done_now"] == t["kept"] and timing["wall_s"] > 0
    assert not list(out.rglob("*.partial")) and not list(out.rglob("*.tmp"))


def test_records_and_token_ids(world, qa) -> None:
    out, m = qa
    table = json.loads((out / "token_table.json").read_text())
    assert table["pre_tokenizer"] == m["pre_tokenizer"]
    words = {ids[0]: w for w, ids in table["words"].items()}
    from sng.world.shards import ShardReader
    e = m["shards"][0]
    reader = ShardReader(world / e["source"])
    rows = _lines(out / e["path"])
    for r in rows[:400]:
        assert set(r) == {"id", "sample", "scene_id", "t", "split", "type", "question", "answer",
                          "tbt_text", "question_ids", "answer_ids", "labels", "refined"}
        assert r["id"] == f"{e['source']}:{r['sample']}:{r['type']}"
        sample = reader[r["sample"]]
        assert (sample.scene_id, sample.t) == (r["scene_id"], r["t"])
        for text, ids in ((r["question"], r["question_ids"]), (r["answer"], r["answer_ids"])):
            assert ids[0] == table["bos"] and ids[-1] == table["eos"]
            assert table["unk"] not in ids
            assert detokenize([words[i] for i in ids[1:-1]]) == text
        if r["type"] in ("plan", "navigation", "decision"):
            assert r["tbt_text"] in r["question"]


def test_same_seed_same_bytes_and_workers(world, qa, tmp_path) -> None:
    _, m = qa
    again = generate(world, tmp_path / "b", workers=2, progress=False)
    assert [e["sha256"] for e in again["shards"]] == [e["sha256"] for e in m["shards"]]
    other = generate(world, tmp_path / "c", AnnotatorSpec(seed=1), progress=False)
    assert [e["sha256"] for e in other["shards"]] != [e["sha256"] for e in m["shards"]]


def test_resume_after_a_failure(world, qa, tmp_path, monkeypatch) -> None:
    _, m = qa
    real = gen.annotate_shard
    calls = []

    def fail_second(*args, **kw):
        calls.append(args[2]["path"])
        if len(calls) == 2:                 # dies inside the second shard
            partial = args[1] / (gen.qa_path(args[2]["path"]) + ".partial")
            partial.parent.mkdir(parents=True, exist_ok=True)
            partial.write_text('{"half": ')
            raise KeyboardInterrupt
        return real(*args, **kw)
    monkeypatch.setattr(gen, "annotate_shard", fail_second)
    with pytest.raises(KeyboardInterrupt):
        generate(world, tmp_path / "r", progress=False)
    half = json.loads((tmp_path / "r/manifest.json").read_text())
    assert [e["source"] for e in half["shards"]] == calls[:1]
    monkeypatch.setattr(gen, "annotate_shard", real)
    done = generate(world, tmp_path / "r", progress=False)
    assert json.loads((tmp_path / "r/timing.json").read_text())["shards_done_now"] == 1
    assert [e["sha256"] for e in done["shards"]] == [e["sha256"] for e in m["shards"]]
    assert done["totals"] == m["totals"]
    # a damaged QA file is done again; a finished run does nothing
    first = tmp_path / "r" / done["shards"][0]["path"]
    first.write_text(first.read_text() + "{}\n")
    generate(world, tmp_path / "r", progress=False)
    assert json.loads((tmp_path / "r/timing.json").read_text())["shards_done_now"] == 1
    assert gen._sha256_file(first) == m["shards"][0]["sha256"]
    generate(world, tmp_path / "r", progress=False)
    assert json.loads((tmp_path / "r/timing.json").read_text())["shards_done_now"] == 0


def test_other_settings_are_refused(world, qa, tmp_path) -> None:
    generate(world, tmp_path / "s", splits=("train",), limit_shards=1, progress=False)
    with pytest.raises(ValueError, match="annotator is .*'seed': 0.*this run has"):
        generate(world, tmp_path / "s", AnnotatorSpec(seed=7), progress=False)
    with pytest.raises(ValueError, match="question_types: unknown"):
        AnnotatorSpec(question_types=("plan", "weather")).build()
    m = generate(world, tmp_path / "s", AnnotatorSpec(seed=7), force=True, progress=False)
    assert m["annotator"]["seed"] == 7
    with pytest.raises(ValueError, match="no manifest"):
        generate(tmp_path / "nowhere", tmp_path / "t", progress=False)
    with pytest.raises(ValueError, match="workers"):
        generate(world, tmp_path / "u", workers=0, progress=False)


def test_evaluate_scores_by_facts_not_strings() -> None:
    f = FactExtractor()(make_sample(**SCENES["slow_for_lead"]))
    right = score_answer("The lead vehicle is 20 m ahead in our lane, moving at 4 m/s.",
                         "scene", f)
    reworded = score_answer("In our lane, the lead vehicle is 21 m ahead, moving at 4 m/s. "
                            "A car is 10 m behind on the left.", "scene", f)
    wrong = score_answer("The lead vehicle is 40 m ahead in our lane, stopped. There is a red "
                         "traffic light 20 m ahead.", "scene", f)
    assert right["answer_correct"] and reworded["answer_correct"]
    assert (reworded["claims"], reworded["wrong_claims"]) == (2, 0)
    assert not wrong["answer_correct"] and wrong["wrong_claims"] == 2
    fut = f.future[:, :2] + [0.5, -0.4]          # a model's trajectory, 0.64 m off
    text = ", ".join(f"({x:.1f}, {y:.1f})" for x, y in fut) + "."
    s = score_answer(text, "trajectory", f)
    assert s["answer_correct"] and s["ade_m"] == pytest.approx(0.64, abs=0.06)
    assert not score_answer(text, "trajectory", f, waypoint_tol_m=0.1)["answer_correct"]
    assert not score_answer("Keep the lane.", "navigation", f)["answer_correct"]   # no maneuver


def _cli(*args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(REPO / "python")}
    return subprocess.run([sys.executable, "-m", "sng.qa", *args], capture_output=True,
                          text=True, env=env, timeout=300, check=False)


def test_command_line(world, qa, tmp_path) -> None:
    out, m = qa
    r = _cli("generate", "--data", str(world), "--out", str(tmp_path / "cli"), "--no-progress",
             "--types", "navigation,trajectory", "--limit-shards", "1")
    assert r.returncode == 0, r.stderr
    cm = json.loads((tmp_path / "cli/manifest.json").read_text())
    assert cm["question_types"] == ["navigation", "trajectory"] and len(cm["shards"]) == 1
    bad = _cli("generate", "--data", str(world), "--out", str(tmp_path / "cli"), "--seed", "3",
               "--no-progress")
    assert bad.returncode == 2 and "annotator is" in bad.stderr
    assert _cli("generate", "--data", str(world), "--types", "weather").returncode == 2
    # evaluate: the kept answers score 1.0; with the navigation left <-> right, lower
    rows = _lines(out / m["shards"][0]["path"])
    answers = tmp_path / "answers.jsonl"
    answers.write_text("".join(json.dumps({"id": r["id"], "answer": r["answer"]}) + "\n"
                               for r in rows))
    res = _cli("evaluate", "--data", str(world), "--answers", str(answers), "--out",
               str(tmp_path / "eval.json"))
    assert res.returncode == 0, res.stderr
    by = json.loads((tmp_path / "eval.json").read_text())["by_type"]
    assert set(by) == set(P.QUESTION_TYPES)
    assert all(v["answer_accuracy"] == 1.0 and v["fact_precision"] == 1.0 for v in by.values())
    swap = {"left": "right", "right": "left"}
    flipped = tmp_path / "flipped.jsonl"
    flipped.write_text("".join(json.dumps({"id": r["id"], "answer": " ".join(
        swap.get(w, w) for w in r["answer"].split(" "))}) + "\n" for r in rows
        if r["type"] == "navigation"))
    res = _cli("evaluate", "--data", str(world), "--answers", str(flipped))
    nav = json.loads(res.stdout)["by_type"]["navigation"]
    turns = [r for r in rows if r["type"] == "navigation" and (" left" in r["answer"] or
                                                              " right" in r["answer"])]
    assert turns and nav["answer_accuracy"] <= 1.0 - len(turns) / nav["answers"] + 1e-9
    v = _cli("validate", "--data", str(world), "--id", rows[0]["id"], "--answer",
             "Bananas.")
    assert v.returncode == 1 and '"ok": false' in v.stdout
    broken = tmp_path / "broken.jsonl"
    broken.write_text('{"id": "nope", "answer": "x"}\n')
    e = _cli("evaluate", "--data", str(world), "--answers", str(broken))
    assert e.returncode == 2 and "is not '<shard>:<sample>:<type>'" in e.stderr


def test_waypoints_of_the_records_are_the_experts(world, qa) -> None:
    out, m = qa
    from sng.world.shards import ShardReader
    e = m["shards"][-1]
    reader = ShardReader(world / e["source"])
    for r in _lines(out / e["path"]):
        if r["type"] != "trajectory":
            continue
        pts = np.array([[float(v) for v in p.strip("().").split(", ")]
                        for p in r["answer"].rstrip(".").split("), (")])
        assert np.abs(pts - reader[r["sample"]].future[:, :2]).max() <= 0.05 + 1e-9
