"""The project tokenizer and its exported table agree; the table encoder is what the runtime ports;
one text rule (C++ ``TbtTokens``) for TBT sentences and free text, reproduced by ``tokenizers``."""

from __future__ import annotations

import json
import random

import pytest
from tokenizers import Regex, Tokenizer, models, pre_tokenizers, processors, trainers

from sng.models.tokenizer import (
    PRE_TOKENIZER_RULE,
    SPLIT_CHARS_RULE,
    TableEncoder,
    TbtTokenizer,
    canonical_text,
    detokenize,
    pre_tokenize,
    split_chars_pre_tokenize,
)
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
    ("(2.5, -0.3)", ["(", "2.5", ",", "-", "0.3", ")"]),
    ("a,b 3.5m", ["a", ",", "b", "3.5", "m"]),
    ("left-2 x-y", ["left", "-", "2", "x-y"]),
    ("5 m/s; 20%!", ["5", "m", "/", "s", ";", "20", "%", "!"]),
])
def test_pre_tokenize_table(text: str, words: list) -> None:
    assert pre_tokenize(text) == words


@pytest.mark.parametrize("bad", ["tourne à gauche", "NaN\u00a0m", "a\x00b", "bell\x07", None,
                                 3.5])
def test_pre_tokenize_rejects_non_ascii_and_non_text(bad: object) -> None:
    with pytest.raises(ValueError, match="text:"):
        pre_tokenize(bad)


def test_rule_names_are_the_cpp_ones() -> None:
    from sng._features import TokenEncoder
    assert TokenEncoder.TextRule() == PRE_TOKENIZER_RULE
    assert TokenEncoder.KnownRules()[0] == SPLIT_CHARS_RULE
    assert PRE_TOKENIZER_RULE in TokenEncoder.KnownRules()


def test_pre_tokenize_is_the_core_rule() -> None:
    from sng import core
    for text in ["(2.5, -0.3), (1.0, 0.0).", "Global planning: keep the lane.", "a,b"]:
        assert pre_tokenize(text) == list(core.TbtTokens(text))


@pytest.mark.parametrize("text,canonical", [
    ("", ""),
    ("turn  left , ( 4 s ) .", "turn left, (4 s)."),
    ("Waypoints :( 0.7 , - 0.3 ),(1.4,0.0).", "Waypoints: (0.7, -0.3), (1.4, 0.0)."),
    ("x -3", "x - 3"),
    ("5 m / s", "5 m/s"),
])
def test_canonical_text(text: str, canonical: str) -> None:
    assert canonical_text(text) == canonical
    assert canonical_text(canonical) == canonical
    assert detokenize(pre_tokenize(canonical)) == canonical


def test_detokenize_rejects_bad_tokens() -> None:
    with pytest.raises(ValueError, match=r"tokens\[1\]: empty"):
        detokenize(["a", ""])
    with pytest.raises(ValueError, match="whitespace"):
        detokenize(["a b"])


def _random_texts(n: int, seed: int) -> list[str]:
    rng = random.Random(seed)
    alphabet = "aZx09.-,()/:;%!'\" \t\nU"
    words = ["turn", "U-turn", "2.5", "-0.3", "(", ")", "m/s", "left-turn", "3.", ".5", "1.2.3"]
    out = []
    for _ in range(n):
        parts = [rng.choice(words) if rng.random() < 0.3 else rng.choice(alphabet)
                 for _ in range(rng.randint(0, 30))]
        out.append("".join(parts))
    return out


def test_tokenizers_pre_tokenizer_equals_the_cpp_rule_on_random_text() -> None:
    """The ``tokenizers`` regex of ``TbtTokenizer.train`` cuts exactly as the C++ rule."""
    texts = _random_texts(5000, seed=3)
    tok = TbtTokenizer.train(texts, max_tokens=128)
    for text in texts:
        want = pre_tokenize(text)
        got = [w for w, _ in tok.tokenizer.pre_tokenizer.pre_tokenize_str(text)]
        assert got == want, text
        ids, mask = tok.encode([text])
        table_ids, table_mask = TableEncoder(tok.token_table()).encode(text)
        assert table_ids == ids[0].tolist() and table_mask == mask[0].tolist(), text


def _split_chars_tokenizer(corpus: list[str]) -> TbtTokenizer:
    """A tokenizer as TbtTokenizer.train made them before the text rule."""
    tok = Tokenizer(models.WordLevel(unk_token="<unk>"))
    tok.pre_tokenizer = pre_tokenizers.Sequence([
        pre_tokenizers.Split(Regex(r"[ \t\n\v\f\r]+"), behavior="removed"),
        pre_tokenizers.Split(Regex(r"[(),.:]"), behavior="isolated")])
    tok.train_from_iterator(corpus, trainers.WordLevelTrainer(
        vocab_size=1 << 20, special_tokens=["<pad>", "<unk>", "<bos>", "<eos>"],
        show_progress=False))
    tok.post_processor = processors.TemplateProcessing(
        single="<bos> $A <eos>", special_tokens=[("<bos>", tok.token_to_id("<bos>")),
                                                 ("<eos>", tok.token_to_id("<eos>"))])
    return TbtTokenizer(Tokenizer.from_str(tok.to_str()), 16)


def test_tokenizers_from_before_the_text_rule_keep_their_rule() -> None:
    old = _split_chars_tokenizer(list(SYNTHETIC_CORPUS))
    assert old.rule == SPLIT_CHARS_RULE
    table = old.token_table()
    assert table["pre_tokenizer"] == SPLIT_CHARS_RULE
    enc = TableEncoder(table)
    assert enc.rule == SPLIT_CHARS_RULE
    for text in list(SYNTHETIC_CORPUS) + ["12.5 m", "a,b"]:   # the old cut, ids as before
        assert enc.encode(text)[0] == old.encode([text])[0][0].tolist(), text
    assert split_chars_pre_tokenize("12.5") == ["12", ".", "5"]
    no_rule = {k: v for k, v in table.items() if k != "pre_tokenizer"}
    assert TableEncoder(no_rule).rule == SPLIT_CHARS_RULE   # the oldest tables: no field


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
    assert tok.rule == PRE_TOKENIZER_RULE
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
        assert split_chars_pre_tokenize(text) == pre_tokenize(text), text   # old tables agree
        assert detokenize(pre_tokenize(text)) == text, text                  # TBT is canonical


def test_qa_text_through_the_project_tokenizer() -> None:
    """SNG-QA answers and TBT sentences through one tokenizer trained on both (phase 2's setup):
    its ``tokenizers`` ids equal the C++ table encoder's, no word unknown; the QA token table
    of sng.qa encodes every TBT sentence without unk."""
    from qa_scenes import SCENES, make_sample

    from sng.qa import phrases
    from sng.qa.facts import FactExtractor
    from sng.qa.grounded import GroundedAnnotator
    from sng.training.tbt_corpus import random_tbts, tokenizer_corpus
    fx = FactExtractor()
    answers = [a for name, kw in sorted(SCENES.items()) for seed in range(3)
               for _, _, a in GroundedAnnotator(seed).annotate(name, fx(make_sample(**kw)))]
    tok = TbtTokenizer.train(tokenizer_corpus(seed=0) + phrases.qa_corpus(), max_tokens=256)
    table = tok.token_table()
    enc = TableEncoder(table)
    ids, mask = tok.encode(answers)
    for i, a in enumerate(answers):
        got_ids, got_mask = enc.encode(a)
        assert got_ids == ids[i].tolist() and got_mask == mask[i].tolist(), a
        assert table["unk"] not in got_ids, a
        assert detokenize(pre_tokenize(a)) == a                   # answers are canonical
    qa_table = TableEncoder(phrases.token_table())
    for text in random_tbts(500, seed=3):
        assert qa_table.table["unk"] not in qa_table.encode(text)[0], text
