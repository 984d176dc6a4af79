"""SNG-VLA's QA mode: the teacher-forced pass, incremental generation and the planning contract."""

from __future__ import annotations

import pytest
import torch

from sng.models import build_model, input_names, preset
from sng.models.sng_vla import generate_answer
from sng.training.export import example_inputs

VOCAB = 64


def qa_model(seed: int = 0) -> tuple[torch.nn.Module, object]:
    cfg = preset("tiny", qa=True, vision={"num_layers": 1},
                 decoder={"num_layers": 2, "vocab_size": VOCAB})
    torch.manual_seed(seed)
    return build_model(cfg).eval(), cfg


def inputs(cfg: object, batch: int, seed: int = 1) -> list[torch.Tensor]:
    x = example_inputs(cfg, batch, seed=seed)
    return [x[k] for k in input_names(cfg)]


def text(rows: list[list[int]]) -> tuple[torch.Tensor, torch.Tensor]:
    t = max([len(r) for r in rows] + [1])
    ids = torch.zeros(len(rows), t, dtype=torch.int64)
    valid = torch.zeros(len(rows), t, dtype=torch.bool)
    for i, r in enumerate(rows):
        ids[i, :len(r)] = torch.tensor(r, dtype=torch.int64)
        valid[i, :len(r)] = True
    return ids, valid


def test_a_row_without_text_plans_exactly_as_the_trajectory_only_forward() -> None:
    model, cfg = qa_model()
    x = inputs(cfg, 3)
    ids, valid = text([[], [2, 9, 3], []])
    with torch.no_grad():
        plain = model(*x)
        traj, logits = model.qa_forward(ids, valid, *x)
    assert logits.shape == (3, 3, VOCAB)
    torch.testing.assert_close(traj[0], plain[0], rtol=0, atol=1e-5)
    torch.testing.assert_close(traj[2], plain[2], rtol=0, atol=1e-5)
    assert (traj[1] - plain[1]).abs().max() > 1e-4      # the text is read


def test_right_padding_changes_nothing_of_a_row() -> None:
    model, cfg = qa_model()
    x = inputs(cfg, 2)
    row = [2, 11, 12, 3, 2, 20, 21, 22]
    alone = text([row])
    padded = text([row, row + [30, 31, 32, 33, 3]])
    with torch.no_grad():
        t1, l1 = model.qa_forward(*alone, *[v[:1] for v in x])
        t2, l2 = model.qa_forward(*padded, *[torch.cat([v[:1], v[1:]]) for v in x])
    torch.testing.assert_close(t2[0], t1[0], rtol=0, atol=1e-5)
    torch.testing.assert_close(l2[0, :len(row)], l1[0], rtol=0, atol=1e-4)


def test_incremental_decoding_equals_the_teacher_forced_pass() -> None:
    model, cfg = qa_model()
    x = inputs(cfg, 2)
    prompts = [[2, 5, 6, 7, 3, 2], [2, 8, 3, 2]]                 # question, [eos], answer [bos]
    answers = [[40, 41, 42, 43], [44, 45, 46, 47]]
    forced, _ = text([p + a for p, a in zip(prompts, answers)])
    fv = torch.zeros_like(forced, dtype=torch.bool)
    for i, (p, a) in enumerate(zip(prompts, answers)):
        fv[i, :len(p) + len(a)] = True
    with torch.no_grad():
        _, logits = model.qa_forward(forced, fv, *x)
        pids, pvalid = text(prompts)                               # row 1 right-padded
        step_logits, k, v, kv, pos = model.qa_prefill(pids, pvalid, *x)
        for t in range(len(answers[0])):
            for i, p in enumerate(prompts):
                torch.testing.assert_close(step_logits[i], logits[i, len(p) - 1 + t],
                                           rtol=0, atol=1e-4)
            tok = torch.tensor([[a[t]] for a in answers])
            step_logits, k, v, kv = model.qa_step(tok, pos + t, k, v, kv)


def test_greedy_generation_stops_at_eos_and_pads_after_it() -> None:
    model, cfg = qa_model()
    x = inputs(cfg, 3)
    ids, valid = text([[2, 5, 3, 2], [2, 6, 7, 3, 2], [2, 9, 3, 2]])
    with torch.no_grad():
        free, free_len = generate_answer(model, ids, valid, x, eos=-1, pad=0, max_new_tokens=5)
    assert free.shape == (3, 5) and free_len.tolist() == [5, 5, 5]   # no eos: cut at the budget
    eos = int(free[1, 2])                 # make row 1's third token the end of its answer
    out, lengths = generate_answer(model, ids, valid, x, eos=eos, pad=0, max_new_tokens=5)
    for r in range(3):
        n = int(lengths[r])
        assert out[r, :n].tolist() == free[r, :n].tolist() and eos not in out[r, :n].tolist()
        if n < out.shape[1]:
            assert int(out[r, n]) == eos and out[r, n + 1:].tolist() == [0] * (out.shape[1] - n - 1)
    assert int(lengths[1]) <= 2


def test_qa_mode_is_sng_vla_only_and_text_inputs_are_checked() -> None:
    with pytest.raises(ValueError, match="qa=True: the QA mode is SNG-VLA"):
        preset("tiny", arch="transfuser", qa=True)
    model, cfg = qa_model()
    x = inputs(cfg, 1)
    with pytest.raises(ValueError, match="text_ids.*outside"):
        model.qa_forward(torch.tensor([[2, VOCAB]]), torch.ones(1, 2, dtype=torch.bool), *x)
    with pytest.raises(ValueError, match="text_ids validity"):
        model.qa_forward(torch.tensor([[2, 3]]), torch.ones(1, 3, dtype=torch.bool), *x)
    with pytest.raises(ValueError, match="prompt_ids: expected int64"):
        model.qa_prefill(torch.tensor([[2.0, 3.0]]), torch.ones(1, 2, dtype=torch.bool), *x)


def test_a_model_without_qa_keeps_its_initialisation() -> None:
    """model.qa changes the embedding init; without it the weights are the ones of before."""
    a = preset("tiny", vision={"num_layers": 1}, decoder={"num_layers": 1})
    torch.manual_seed(0)
    w = build_model(a).decoder.embed_tokens.weight.detach()
    assert 0.9 < float(w.std()) < 1.1                          # nn.Embedding's N(0, 1)
    cfg = preset("tiny", qa=True, vision={"num_layers": 1}, decoder={"num_layers": 1})
    torch.manual_seed(0)
    q = build_model(cfg).decoder.embed_tokens.weight.detach()
    assert abs(float(q.std()) - cfg.decoder.hidden_size ** -0.5) < 0.01
