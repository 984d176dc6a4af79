"""The node's explanation channel with a real QA-capable export: --replay publishes explanation_t
at its own rate with the answer Python generates from the same inputs, live it arrives over LCM,
and a model without the QA mode is refused when explanations are asked for."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import lcm
import numpy as np
import pytest
import torch
from conftest import binary
from runtime_helpers import Planner, write_config

import sng
from sng import _runtime
from sng.bus import Collector
from sng.eval import handmade
from sng.runtime import messages, path_follower

STAMPS = [5_000_000 + k * 100_000 for k in range(10)]   # 1 s at 10 Hz
EGO = (0.0, 0.0, 0.0, 8.0)                                # standing still on the road's start


@pytest.fixture(scope="module")
def qa_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A QA-capable tiny SNG-VLA with random weights, exported like a trained one."""
    from sng.models import build_model, preset
    from sng.models.tokenizer import TbtTokenizer
    from sng.training.export import export
    from sng.training.tbt_corpus import tokenizer_corpus
    from sng.training.trainer import CHECKPOINT_FORMAT
    root = tmp_path_factory.mktemp("qa_model")
    cfg = preset("tiny", qa=True, vision={"num_layers": 1},
                 decoder={"num_layers": 1, "vocab_size": 2304})
    tok = TbtTokenizer.train(tokenizer_corpus(seed=0, qa=True), cfg.decoder.max_text_tokens)
    torch.manual_seed(0)
    model = build_model(cfg)
    table = tok.token_table()
    with torch.no_grad():   # tied LM head: logit 0 for [pad], [unk], [bos], so words win
        model.decoder.embed_tokens.weight[[table["pad"], table["unk"], table["bos"]]] = 0.0
    torch.save({"format": CHECKPOINT_FORMAT, "model_config": cfg.to_dict(),
                "model": model.state_dict(), "tokenizer": tok.tokenizer.to_str(),
                "token_table": tok.token_table(), "config": {}, "val": {}}, root / "ckpt.pt")
    out = root / "qa.pt"
    assert export(root / "ckpt.pt", out, name="qa_random")["parity_max_abs_diff"] <= 1e-4
    return out


def _scene_messages(utime: int) -> dict[str, bytes]:
    xy, man = handmade.straight_road()
    return {"ROUTE": messages.route_msg(1, 1, xy, man).encode(),
            "OBJECTS": messages.objects_msg(utime, np.zeros((0, 10))).encode(),
            "CAMERA_FRONT": messages.image_msg(utime, rgb=handmade.synthetic_camera_image())
            .encode(),
            "EGO_STATE": messages.ego_state_msg(utime, *EGO).encode()}


def _python_answer(model_path: Path, question_type: str, max_tokens: int) -> tuple[str, str]:
    """(answer, error) that Python generates from the runtime's model inputs of the scene."""
    from sng._features import TokenEncoder
    from sng.models.sng_vla import generate_answer
    from sng.training.export import read_extra_files
    meta, table = read_extra_files(model_path)
    m = _scene_messages(STAMPS[0])
    rt = _runtime.PlanModelInputs(m["ROUTE"], m["EGO_STATE"], m["CAMERA_FRONT"],
                                  json.dumps(meta), json.dumps(table))
    assert rt["called"], rt["reason"]
    enc = TokenEncoder.FromJson(json.dumps(table))
    prompt = enc.EncodeText(meta["qa"]["prompts"][question_type],
                            meta["qa"]["max_prompt_tokens"]) + [table["bos"]]
    ids = torch.tensor([prompt])
    inputs = [torch.from_numpy(np.asarray(rt[k]))[None] for k in
              ("tbt_ids", "tbt_mask", "path", "path_mask")]
    inputs += [torch.tensor([int(rt["command"])]), torch.from_numpy(rt["image"])[None],
               torch.from_numpy(rt["ego"])[None]]
    out, n = generate_answer(torch.jit.load(str(model_path)), ids, torch.ones_like(
        ids, dtype=torch.bool), inputs, table["eos"], table["pad"], max_tokens)
    try:
        return enc.Decode(out[0, :int(n[0])].tolist()), ""
    except ValueError as e:
        return "", str(e)


def test_replay_publishes_the_answer_python_generates_at_its_own_rate(qa_file: Path,
                                                                     tmp_path: Path) -> None:
    log_in, log_out = tmp_path / "in.lcmlog", tmp_path / "out.lcmlog"
    ev = lcm.EventLog(str(log_in), "w", overwrite=True)
    for u in STAMPS:
        for ch, data in _scene_messages(u).items():
            ev.write_event(u + (ch == "EGO_STATE"), ch, data)
    ev.close()
    cfg = tmp_path / "replay.cfg"
    cfg.write_text("rate_hz = 10\nnum_threads = 1\nexplain_rate_hz = 5\n"
                   "explain_question = scene\nexplain_max_tokens = 12\n")
    p = subprocess.run([str(binary("sng_planner")), "--replay", str(log_in), "--out",
                        str(log_out), "--config", str(cfg), "--model", str(qa_file)],
                       capture_output=True, text=True, timeout=120, check=False)
    assert p.returncode == 0, p.stderr
    events = list(lcm.EventLog(str(log_out), "r"))
    trajs = [sng.trajectory_t.decode(e.data) for e in events if e.channel == "TRAJECTORY"]
    expl = [sng.explanation_t.decode(e.data) for e in events
            if e.channel == "PLANNER_EXPLANATION"]
    planned = [t.utime for t in trajs if t.status == sng.trajectory_t.STATUS_OK]
    assert len(planned) >= 8
    # 5 Hz of 10 Hz cycles: every other planned cycle, each after the trajectory it explains
    assert [e.plan_utime for e in expl] == planned[::2]
    want, error = _python_answer(qa_file, "scene", 12)
    assert want and not error        # the random model writes words (see qa_file)
    meta = json.loads(qa_file.with_suffix(".json").read_text())
    for e in expl:
        assert e.question_type == "scene" and e.question == meta["qa"]["prompts"]["scene"]
        assert e.generate_ms > 0 and e.utime == e.plan_utime
        if error:
            assert e.valid == 0 and error in e.reason, (error, e.reason)
        else:
            assert e.valid == 1 and e.answer == want and e.reason == ""
            assert 0 < e.num_tokens <= 12 and e.truncated == (e.num_tokens == 12)


def test_live_explanations_arrive_over_lcm(qa_file: Path, lcm_url: str, tmp_path: Path) -> None:
    cfg = write_config(tmp_path / "planner.cfg", lcm_url, rate_hz=10, explain_rate_hz=2,
                       explain_max_tokens=8, max_ego_state_age_ms=5000, max_image_age_ms=5000,
                       max_objects_age_ms=5000)
    with Planner(qa_file, cfg), Collector(lcm_url, ["PLANNER_EXPLANATION", "TRAJECTORY"]) as c:
        lc = lcm.LCM(lcm_url)
        for ch, data in _scene_messages(1_000_000).items():
            lc.publish(ch, data)
        got = c.wait("PLANNER_EXPLANATION", 1, 30.0)
        e = sng.explanation_t.decode(got[0])
        assert e.question_type == "decision" and e.num_tokens <= 8
        assert e.valid == 1 or e.reason


def test_a_model_without_the_qa_mode_cannot_explain(tmp_path: Path) -> None:
    plain = tmp_path / "follower.pt"
    path_follower.save(plain)
    cfg = tmp_path / "p.cfg"
    cfg.write_text("explain_rate_hz = 1\n")
    p = subprocess.run([str(binary("sng_planner")), "--benchmark", "--iterations", "1",
                        "--config", str(cfg), "--model", str(plain)],
                       capture_output=True, text=True, timeout=60, check=False)
    assert p.returncode == 3, p.stderr
    assert "the model cannot explain" in p.stderr and "no 'qa' block" in p.stderr, p.stderr
    bad = tmp_path / "bad.cfg"
    bad.write_text("explain_rate_hz = -1\n")
    p = subprocess.run([str(binary("sng_planner")), "--print-config", "--config", str(bad)],
                       capture_output=True, text=True, timeout=60, check=False)
    assert p.returncode == 2 and "explain_rate_hz" in p.stderr, p.stderr
