"""QA training on a tiny world dataset: the join of QA pairs through the cache, the joint loss,
validation, and a QA-capable export that answers through its traced methods."""

from __future__ import annotations

import csv
import hashlib
import json
from pathlib import Path

import pytest
import torch

from sng.qa.model_text import prompt_text, runtime_prompts
from sng.training.config import load_config
from sng.training.export import example_inputs, export, read_extra_files
from sng.training.qa_data import collate_text, pick_pair, qa_losses
from sng.training.trainer import train

TBT = "In 35 m (4 s), turn left."
ANSWERS = {
    "navigation": "After about 35 m, make a left turn.",
    "scene": "Our lane is clear for the next 60 m. There is no traffic light ahead.",
    "decision": "Accelerate because our lane is clear for the next 60 m. Stay in our lane.",
}
QUESTIONS = {
    "navigation": f"The current navigation information is: {TBT} What does the navigation tell "
                  "the driver?",
    "scene": "Describe the lead vehicle, the traffic light and the vehicles that matter, with "
             "their positions.",
    "decision": f"The current navigation information is: {TBT} What should the ego vehicle do "
                "next, and why?",
}


def write_qa(data: Path, out: Path, long_answer_every: int = 0) -> Path:
    """A QA folder in sng-qa generate's layout for every shard of ``data``: three pairs per
    sample (navigation, scene, decision); with ``long_answer_every`` each k-th decision answer is
    made 200 tokens long."""
    manifest = json.loads((data / "manifest.json").read_text())
    shards, k = [], 0
    for s in manifest["shards"]:
        path = s["path"].replace(".sng", ".qa.jsonl")
        (out / path).parent.mkdir(parents=True, exist_ok=True)
        lines = []
        for i in range(int(s["samples"])):
            for t in ("navigation", "scene", "decision"):
                answer = ANSWERS[t]
                if t == "decision" and long_answer_every and k % long_answer_every == 0:
                    answer = " ".join(["Stay in our lane."] * 50)
                k += t == "decision"
                lines.append(json.dumps({"id": f"{s['path']}:{i}:{t}", "sample": i, "type": t,
                                         "question": QUESTIONS[t], "answer": answer,
                                         "tbt_text": TBT, "split": s["split"]}))
        (out / path).write_text("\n".join(lines) + "\n")
        shards.append({"path": path, "source": s["path"], "split": s["split"],
                       "samples": s["samples"]})
    (out / "manifest.json").write_text(json.dumps({
        "format_version": 1, "shards": shards, "dataset": {
            "path": str(data), "manifest_sha256": hashlib.sha256(
                (data / "manifest.json").read_bytes()).hexdigest()}}))
    return out


def qa_cfg(tmp_path: Path, data: Path, qa: Path, *extra: str) -> dict:
    return load_config(None, [
        f"data.root={data}", "data.num_workers=0", "train.batch_size=4", "train.progress=false",
        f"train.out_dir={tmp_path / 'run'}", f"data.cache_dir={tmp_path / 'cache'}",
        "model.decoder.num_layers=1", "model.vision.num_layers=1", "train.threads=1",
        "train.log_every=1", "model.qa=true", "model.decoder.vocab_size=2304",
        f"qa.root={qa}", "qa.types=[navigation, scene, decision]", *extra])


@pytest.fixture(scope="module")
def qa_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, Path]:
    """Dataset, QA folder (every 4th decision answer too long) and a 6-step QA run on it."""
    from training_data import write_dataset
    root = tmp_path_factory.mktemp("qa")
    data = write_dataset(root / "data", per_scene=4)
    qa = write_qa(data, root / "qa", long_answer_every=4)
    train(qa_cfg(root, data, qa, "train.max_steps=6", "train.epochs=2"))
    return root, data, qa


def test_collate_marks_the_answer_tokens_as_targets() -> None:
    items = [{"x": torch.tensor(1.0), "text_ids": torch.tensor([2, 7, 3, 2, 8, 9, 3]),
              "prompt_len": torch.tensor(3)},
             {"x": torch.tensor(2.0), "text_ids": torch.zeros(0, dtype=torch.int64),
              "prompt_len": torch.tensor(0)}]
    b = collate_text(items, pad=0)
    assert b["text_ids"].tolist() == [[2, 7, 3, 2, 8, 9, 3], [0] * 7]
    assert b["text_valid"].tolist() == [[True] * 7, [False] * 7]
    # positions 3..5 ([bos] of the answer, 8, 9) predict 8, 9, [eos]
    assert b["answer_mask"].tolist() == [[False] * 3 + [True] * 3 + [False], [False] * 7]
    logits = torch.full((2, 7, 12), -10.0)
    logits[0, 3, 8] = logits[0, 4, 9] = logits[0, 5, 1] = 10.0    # right, right, wrong
    ce, n, correct = qa_losses(logits, b["text_ids"], b["answer_mask"])
    assert int(n) == 3 and int(correct) == 2 and float(ce) > 1.0
    none = collate_text([items[1]], pad=0)
    ce0, n0, _ = qa_losses(torch.zeros(1, 1, 12), none["text_ids"], none["answer_mask"])
    assert int(n0) == 0 and float(ce0) == 0.0


def test_pair_draw_is_seeded_and_keeps_the_plain_share() -> None:
    pairs = range(10, 13)
    draws = [pick_pair(pairs, s, 0.25, 0) for s in range(4000)]
    assert draws == [pick_pair(pairs, s, 0.25, 0) for s in range(4000)]
    assert abs(draws.count(-1) / 4000 - 0.25) < 0.03
    assert {d for d in draws if d >= 0} == set(pairs)
    assert [pick_pair(pairs, None, 0.9, p) for p in range(4)] == [10, 11, 12, 10]
    assert pick_pair(range(0), 5, 0.0, 0) == -1


def test_qa_training_logs_both_losses_and_validates_per_type(qa_run: tuple) -> None:
    root, _, _ = qa_run
    rows = list(csv.DictReader((root / "run" / "train.csv").open()))
    assert len(rows) == 6
    for r in rows:
        assert float(r["text_ce"]) > 0 and float(r["traj_l1"]) > 0
        assert abs(float(r["loss"]) - float(r["traj_l1"]) - float(r["text_ce"])) < 1e-3
    val = list(csv.DictReader((root / "run" / "val.csv").open()))[-1]
    for key in ("l2_mean", "qa_ce", "qa_token_acc", "qa_l2_mean", "qa_ce_navigation",
                "qa_ce_scene", "qa_ce_decision"):
        assert key in val, key
    meta = [json.loads(p.read_text()) for p in (root / "cache").rglob("qa-*/meta.json")]
    train_meta = next(m for m in meta if m["split"] == "train")
    # 12 train samples x 3 pairs; each 4th decision answer (3 of 12) is too long and left out
    assert train_meta["samples"] == 12
    assert train_meta["left_out"] == {"prompt_too_long": 0, "answer_too_long": 3}
    assert train_meta["pairs"] == 12 * 3 - 3
    assert train_meta["pairs_by_type"] == {"navigation": 12, "scene": 12, "decision": 9}


def test_a_qa_folder_of_another_dataset_is_refused(qa_run: tuple, tmp_path: Path) -> None:
    from training_data import write_dataset
    _, data, _ = qa_run
    other = write_dataset(tmp_path / "other", per_scene=3)
    qa = write_qa(other, tmp_path / "qa_other")
    with pytest.raises(ValueError, match="made from dataset manifest"):
        train(qa_cfg(tmp_path, data, qa, "train.max_steps=1"))


@pytest.mark.parametrize("bad,message", [
    (["qa.root="], "qa.root"),
    (["model.qa=false"], "qa.root"),
    (["qa.types=[plan, weather]"], "qa.types"),
    (["qa.plain_share=1.0"], "qa.plain_share"),
    (["qa.text_weight=-1"], "qa.text_weight"),
    (["data.cache=false"], "data.cache"),
])
def test_bad_qa_options_are_named(tmp_path: Path, bad: list, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        cfg = qa_cfg(tmp_path, tmp_path / "data", tmp_path / "qa", *bad)
        from sng.training.qa_data import check_types
        check_types(cfg["qa"]["types"])


def test_qa_export_answers_through_its_traced_methods(qa_run: tuple) -> None:
    from sng._features import TokenEncoder
    from sng.models import build_model, input_names
    from sng.models.config import ModelConfig
    from sng.models.sng_vla import generate_answer
    from sng.qa.model_text import TextEncoder
    from sng.training.trainer import load_checkpoint
    root, _, _ = qa_run
    out = root / "models" / "qa.pt"
    meta = export(root / "run" / "last.pt", out, name="qa")
    assert meta["parity_max_abs_diff"] <= 1e-4
    stored, table = read_extra_files(out)
    assert stored["qa"]["methods"] == ["qa_prefill", "qa_step", "qa_plan"]
    assert stored["qa"]["prompts"] == runtime_prompts()
    assert stored["qa"]["prompts"]["decision"] == "What should the ego vehicle do next, and why?"
    loaded = torch.jit.load(str(out))
    cfg = ModelConfig.from_dict(stored["config"])
    eager = build_model(cfg).eval()
    eager.load_state_dict(load_checkpoint(root / "run" / "last.pt")["model"])
    x = example_inputs(cfg, 2, seed=4)
    args = [x[k] for k in input_names(cfg)]
    enc = TextEncoder(table)
    rows = [enc(prompt_text(QUESTIONS[t], TBT), 48) + [table["bos"]] for t in ("scene",
                                                                               "decision")]
    ids = torch.full((2, max(map(len, rows))), table["pad"], dtype=torch.int64)
    valid = torch.zeros_like(ids, dtype=torch.bool)
    for i, r in enumerate(rows):
        ids[i, :len(r)] = torch.tensor(r)
        valid[i, :len(r)] = True
    got, n_got = generate_answer(loaded, ids, valid, args, table["eos"], table["pad"], 12)
    want, n_want = generate_answer(eager, ids, valid, args, table["eos"], table["pad"], 12)
    assert got.tolist() == want.tolist() and n_got.tolist() == n_want.tolist()
    # the planning contract is unchanged: forward with the usual inputs, (B, 8, 3)
    assert loaded(*args).shape == (2, 8, 3)
    dec = TokenEncoder.FromJson(json.dumps(table))
    assert dec.decodable() == (True, "")
    assert dec.Decode(enc(ANSWERS["scene"], 64)[1:]) == ANSWERS["scene"]


def test_a_model_without_qa_exports_as_before(tmp_path: Path) -> None:
    train(load_config(None, [
        "data.kind=synthetic", "data.num_workers=0", "data.synthetic_train=16",
        "data.synthetic_val=8", "train.batch_size=8", "train.progress=false",
        "model.vision.num_layers=1", "model.decoder.num_layers=1", "train.threads=1",
        "train.max_steps=1", f"train.out_dir={tmp_path}"]))
    out = tmp_path / "plain.pt"
    meta = export(tmp_path / "last.pt", out, name="plain")
    assert "qa" not in meta and "qa" not in read_extra_files(out)[0]
    assert not hasattr(torch.jit.load(str(out)), "qa_prefill")


def test_model_eval_scores_the_files_answers_and_plans(qa_run: tuple, tmp_path: Path) -> None:
    """sng.qa.model_eval on the exported file: an answer per sample and type, scored by facts,
    planning of forward, after the plan answer (no plan pairs here: none) and of a baseline."""
    from sng.qa.model_eval import evaluate_model
    root, data, qa = qa_run
    out = tmp_path / "qa.pt"
    export(root / "run" / "last.pt", out, name="qa")
    r = evaluate_model(out, data, qa, "val", tmp_path / "eval", max_samples=4, batch_size=3,
                       examples=2, baseline=out)
    assert r["samples"] == 4 and r["answers"] == 4 * 3
    assert set(r["by_type"]) == {"navigation", "scene", "decision"}
    for s in r["by_type"].values():
        assert s["answers"] == 4 and 0.0 <= s["answer_accuracy"] <= 1.0
    lines = [json.loads(x) for x in (tmp_path / "eval" / "answers.jsonl").read_text().splitlines()]
    assert {x["type"] for x in lines} == {"navigation", "scene", "decision"}
    # the baseline is the same file here: the same plans, the same metrics
    assert r["planning"]["baseline_forward"] == r["planning"]["plain"]
    assert r["planning"]["after_plan_answer"] == {}
    assert sorted(p.name for p in (tmp_path / "eval").glob("example_*.png")) == [
        "example_00.png", "example_01.png"]
    assert json.loads((tmp_path / "eval" / "qa_eval.json").read_text())["answers"] == 12
