"""The TBT tokenizer and its exported table agree; the table encoder is what the runtime ports."""

from __future__ import annotations

import json

import pytest

from sng.models.tokenizer import (PRE_TOKENIZER_RULE, TableEncoder, TbtTokenizer,
                                  pre_tokenize)
from sng.training.synthetic import SYNTHETIC_CORPUS


@pytest.fixture(scope="module")
def tok() -> TbtTokenizer:
    return TbtTokenizer.train(list(SYNTHETIC_CORPUS), max_tokens=16)


@pytest.mark.parametrize("text,words", [
    ("", []),
    ("   ", []),
    ("turn", ["turn"]),
    ("In 35 m (4 s), turn left.", ["In", "35", "m", "(", "4", "s", ")", ",", "turn", "left",
                                   "."]),
    ("Hint: take the third exit.", ["Hint", ":", "take", "the", "third", "exit", "."]),
    ("make a U-turn.", ["make", "a", "U-turn", "."]),
    ("((x)).:", ["(", "(", "x", ")", ")", ".", ":"]),
    ("a\tb\nc\r\x0bd\x0ce", ["a", "b", "c", "d", "e"]),
    ("turn turn", ["turn", "turn"]),
])
def test_pre_tokenize_table(text: str, words: list) -> None:
    assert pre_tokenize(text) == words


@pytest.mark.parametrize("bad", ["tourne à gauche", "NaN\u00a0m", None, 3.5])
def test_pre_tokenize_rejects_non_ascii_and_non_text(bad: object) -> None:
    with pytest.raises(ValueError, match="text:"):
        pre_tokenize(bad)


@pytest.mark.parametrize("text", [
    "", "In", "In 35 m (4 s), turn left.", "turn turn turn", "unseen words here",
    "In 35 m (4 s), enter the roundabout and take the third exit. Then turn left. " * 2,
    "Now, take the third exit. Then enter the left turn lane and turn left.",
    "Continue for 250 m (20 s).", "NaN m", "(", "...",
])
def test_table_encoder_equals_tokenizer(tok: TbtTokenizer, text: str) -> None:
    table = json.loads(json.dumps(tok.token_table()))   # as the runtime reads it
    ids, mask = tok.encode([text])
    got_ids, got_mask = TableEncoder(table).encode(text)
    assert got_ids == ids[0].tolist() and got_mask == mask[0].tolist()
    assert len(got_ids) == 16 and got_ids[0] == table["bos"]
    assert got_ids[sum(got_mask) - 1] == table["eos"]


def test_table_fields(tok: TbtTokenizer) -> None:
    table = tok.token_table()
    assert table["pre_tokenizer"] == PRE_TOKENIZER_RULE
    assert {table[k] for k in ("pad", "unk", "bos", "eos")} == {0, 1, 2, 3}
    ids = [i for v in table["words"].values() for i in v]
    assert len(ids) == len(set(ids)) == tok.vocab_size - 4
    assert TableEncoder(table).encode("zebra")[0][1] == table["unk"]


@pytest.mark.parametrize("bad,message", [({}, "missing field"), ({"max_tokens": 4}, "missing")])
def test_bad_table_is_named(bad: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        TableEncoder(bad)


def test_empty_corpus_and_tiny_length_are_rejected() -> None:
    with pytest.raises(ValueError, match="corpus: empty"):
        TbtTokenizer.train([], 16)
    with pytest.raises(ValueError, match="max_tokens"):
        TbtTokenizer.train(["a"], 1)


def test_save_and_load_round_trip(tmp_path, tok: TbtTokenizer) -> None:
    tok.save(tmp_path / "t.json")
    again = TbtTokenizer.load(tmp_path / "t.json", 16)
    text = "In 35 m (4 s), turn left."
    assert (again.encode([text])[0] == tok.encode([text])[0]).all()
    with pytest.raises(ValueError, match="does not exist"):
        TbtTokenizer.load(tmp_path / "missing.json", 16)


def test_table_equals_tokenizer_on_10000_random_tbts() -> None:
    """The issue's proof: on 10,000 random TBT sentences of the SNG core, the pure table
    encoder gives exactly the trained tokenizer's ids and mask, without any unknown word."""
    pytest.importorskip("sng._sng_core", reason="SNG core bindings not built")
    from sng.training.tbt_corpus import random_tbts, tokenizer_corpus
    tokenizer = TbtTokenizer.train(tokenizer_corpus(seed=0), max_tokens=32)
    encoder = TableEncoder(json.loads(json.dumps(tokenizer.token_table())))
    texts = random_tbts(10_000, seed=12345)
    ids, mask = tokenizer.encode(texts)
    unk = tokenizer.token_table()["unk"]
    for i, text in enumerate(texts):
        got_ids, got_mask = encoder.encode(text)
        assert got_ids == ids[i].tolist() and got_mask == mask[i].tolist(), text
        assert unk not in got_ids and got_mask[-1] is False, text   # fits, nothing unknown


def test_pre_tokenize_equals_core_tbt_tokens_on_random_tbts() -> None:
    pytest.importorskip("sng._sng_core", reason="SNG core bindings not built")
    from sng import core
    from sng.training.tbt_corpus import random_tbts
    for text in random_tbts(2000, seed=7):
        assert pre_tokenize(text) == list(core.TbtTokens(text)), text
