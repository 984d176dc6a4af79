"""A local Hugging Face tokenizer folder (byte-level BPE, as Qwen2.5's) and its token table:
HF ids == the Python table encoder == the C++ runtime encoder on 10,000 random TBTs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from tokenizers import Regex, Tokenizer, decoders, models, pre_tokenizers, trainers

from sng.models.hf_tokenizer import HfTbtTokenizer
from sng.models.tokenizer import WS_PREFIX_RULE, TableEncoder, ws_prefix_pre_tokenize
from sng.training.tbt_corpus import TBT_NUMBERS, covering_tbts, random_tbts, tokenizer_corpus

#: Qwen2's pre-tokenizer regex (published in its tokenizer.json): digits one by one, a letter run
#: with one optional leading non-letter, punctuation runs with an optional leading space.
QWEN2_PATTERN = (r"(?i:'s|'t|'re|'ve|'m|'ll|'d)|[^\r\n\p{L}\p{N}]?\p{L}+|\p{N}"
                 r"| ?[^\s\p{L}\p{N}]+[\r\n]*|\s*[\r\n]+|\s+(?!\S)|\s+")
EOT = "<|endoftext|>"
MAX_TOKENS = 48


def _write_folder(folder: Path, style: str, vocab_size: int = 600) -> Path:
    """A byte-level BPE trained on the TBT corpus, saved as a HF tokenizer folder."""
    tok = Tokenizer(models.BPE())
    if style == "qwen2":
        tok.pre_tokenizer = pre_tokenizers.Sequence([
            pre_tokenizers.Split(Regex(QWEN2_PATTERN), behavior="isolated"),
            pre_tokenizers.ByteLevel(add_prefix_space=False, use_regex=False)])
    else:   # GPT-2: the regex inside ByteLevel (" ?\p{N}+": whole space-prefixed numbers)
        tok.pre_tokenizer = pre_tokenizers.ByteLevel(add_prefix_space=False, use_regex=True)
    tok.decoder = decoders.ByteLevel()
    tok.train_from_iterator(tokenizer_corpus(seed=1, sentences=3000), trainers.BpeTrainer(
        vocab_size=vocab_size, special_tokens=[EOT], show_progress=False,
        initial_alphabet=pre_tokenizers.ByteLevel.alphabet()))
    folder.mkdir(parents=True, exist_ok=True)
    tok.save(str(folder / "tokenizer.json"))
    (folder / "tokenizer_config.json").write_text(json.dumps({   # as Qwen2.5's: no bos token
        "tokenizer_class": "PreTrainedTokenizerFast", "bos_token": None, "eos_token": EOT,
        "pad_token": EOT, "unk_token": None, "model_max_length": 32768}))
    return folder


@pytest.fixture(scope="module", params=["qwen2", "gpt2"])
def hf_tok(request, tmp_path_factory) -> HfTbtTokenizer:
    folder = _write_folder(tmp_path_factory.mktemp(f"hf_{request.param}"), request.param)
    return HfTbtTokenizer.load(folder, MAX_TOKENS)


@pytest.fixture(scope="module")
def texts() -> list[str]:
    return random_tbts(10_000, seed=7)


def test_folder_loads_with_transformers(hf_tok: HfTbtTokenizer) -> None:
    from transformers import PreTrainedTokenizerFast
    assert isinstance(hf_tok.hf, PreTrainedTokenizerFast)
    eot = hf_tok.hf.convert_tokens_to_ids(EOT)
    assert hf_tok.ids == {"bos": eot, "eos": eot, "pad": eot, "unk": eot}   # Qwen-like specials
    # the premise of the table: the sentence-initial and the space-prefixed form differ
    assert hf_tok.raw_ids(["In"])[0] != hf_tok.raw_ids([" In"])[0]


def test_ten_thousand_tbts_hf_equals_table_equals_cpp(hf_tok: HfTbtTokenizer,
                                                      texts: list[str]) -> None:
    from sng import _runtime as runtime  # built by scripts/setup.sh; a missing build fails
    table = json.loads(json.dumps(hf_tok.token_table()))     # as the runtime reads it
    assert table["pre_tokenizer"] == WS_PREFIX_RULE
    ids, mask = hf_tok.encode(texts)
    assert mask.sum(1).max() < MAX_TOKENS                    # nothing truncated: full sentences
    py_enc = TableEncoder(table)
    cpp_enc = runtime.TokenEncoder.FromJson(json.dumps(table))
    unk = table["unk"]
    for i, text in enumerate(texts):
        got_ids, got_mask = py_enc.encode(text)
        assert got_ids == ids[i].tolist() and got_mask == mask[i].tolist(), text
        cpp_ids, cpp_mask = cpp_enc.Encode(text)
        assert np.array_equal(cpp_ids, ids[i]) and np.array_equal(cpp_mask, mask[i]), text
        assert unk not in ids[i, 1:mask[i].sum() - 1]       # every word found in the table
    assert cpp_enc.PreTokenize(texts[0]) == ws_prefix_pre_tokenize(texts[0])


def test_table_covers_the_whole_grammar(hf_tok: HfTbtTokenizer) -> None:
    words = hf_tok.token_table()["words"]
    for n in TBT_NUMBERS:
        assert f" {n}" in words and f" ({n}" in words, n
    for w in ("In", "Continue", "Now,", " Then", " and", " U-turn.", " roundabout", " twelfth",
              " s),", " s)."):
        assert w in words, w
    assert not any(w.startswith(" ") and w[1:] in ("In", "Continue") for w in words)


@pytest.mark.parametrize("text", ["", "In", "In In", "In  35", " In", "In 35 m (4 s), go.",
                                  "In nan m", "In 35 m (4 s), turn left. " * 3])
def test_table_encoder_on_edge_texts(hf_tok: HfTbtTokenizer, text: str) -> None:
    """Empty, one word, duplicates, NaN and truncation: the table agrees with the HF ids when
    every word is in the table, and marks an unknown word with unk otherwise."""
    table = hf_tok.token_table()
    got, _ = TableEncoder(table).encode(text)
    ids, _ = hf_tok.encode([text])
    if all(w in table["words"] for w in ws_prefix_pre_tokenize(text)):
        assert got == ids[0].tolist()
    else:
        assert table["unk"] in got


@pytest.mark.parametrize("max_tokens", [2, 3, 5, 8])
def test_truncation_keeps_eos(hf_tok: HfTbtTokenizer, max_tokens: int) -> None:
    short = HfTbtTokenizer.load(hf_tok.folder, max_tokens)
    table = short.token_table()
    text = "In 35 m (4 s), enter the roundabout and take the third exit. Then turn left."
    ids, mask = short.encode([text])
    assert TableEncoder(table).encode(text) == (ids[0].tolist(), mask[0].tolist())
    assert mask[0].all() and ids[0, -1] == table["eos"] and ids[0, 0] == table["bos"]


def test_missing_tokenizer_json_names_the_file(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="tokenizer.json"):
        HfTbtTokenizer.load(tmp_path, MAX_TOKENS)
    with pytest.raises(ValueError, match="not a directory"):
        HfTbtTokenizer.load(tmp_path / "absent", MAX_TOKENS)
    (tmp_path / "tokenizer.json").write_text("{not json")
    with pytest.raises(ValueError, match="cannot be loaded"):
        HfTbtTokenizer.load(tmp_path, MAX_TOKENS)


def test_word_the_table_cannot_encode_is_named(tmp_path: Path) -> None:
    """A word-level tokenizer that lacks a TBT word maps it to unk: the export names the word."""
    vocab = {"<unk>": 0, "<eos>": 1, **{w: i + 2 for i, w in enumerate(["In", " 35", " m"])}}
    tok = Tokenizer(models.WordLevel(vocab, unk_token="<unk>"))
    tok.pre_tokenizer = pre_tokenizers.Split(Regex(r"\s?\S+"), behavior="isolated")
    tok.save(str(tmp_path / "tokenizer.json"))
    (tmp_path / "tokenizer_config.json").write_text(json.dumps(
        {"eos_token": "<eos>", "unk_token": "<unk>"}))
    hf = HfTbtTokenizer.load(tmp_path, MAX_TOKENS)
    assert hf.token_table(["In 35 m"])["words"] == {"In": [2], " 35": [3], " m": [4]}
    with pytest.raises(ValueError, match=r"word ' \(4': .* maps it to unk"):
        hf.token_table(["In 35 m (4 s), turn left."])


def test_pre_tokenizer_joining_across_spaces_is_refused(tmp_path: Path) -> None:
    """A BPE without a pre-tokenizer learns merges across spaces; where they change a word's ids
    inside a sentence the export refuses instead of writing a table that disagrees."""
    tok = Tokenizer(models.BPE())
    tok.train_from_iterator(["In 35 m"] * 50 + ["In", " 35", " m"], trainers.BpeTrainer(
        vocab_size=40, special_tokens=[EOT], show_progress=False))
    tok.save(str(tmp_path / "tokenizer.json"))
    (tmp_path / "tokenizer_config.json").write_text(json.dumps({"eos_token": EOT}))
    hf = HfTbtTokenizer.load(tmp_path, MAX_TOKENS)
    assert hf.raw_ids(["In 35 m"])[0] != [i for w in hf.raw_ids(["In", " 35", " m"]) for i in w]
    with pytest.raises(ValueError, match="encodes it differently inside 'In 35 m'"):
        hf.token_table(["In 35 m"])


def test_covering_tbts_hold_every_word_of_random_tbts(texts: list[str]) -> None:
    cover = {w for s in covering_tbts() for w in ws_prefix_pre_tokenize(s)}
    assert {w for s in texts for w in ws_prefix_pre_tokenize(s)} <= cover


SMALL_TRAIN = ["data.kind=synthetic", "data.num_workers=0", "data.synthetic_train=16",
               "data.synthetic_val=16", "train.batch_size=16", "train.progress=false",
               "model.vision.num_layers=1", "model.decoder.num_layers=1", "train.threads=1",
               "train.max_steps=1", "model.decoder.vocab_size=640"]


def test_training_switch_uses_the_folder_and_export_writes_its_table(tmp_path: Path) -> None:
    from sng import _runtime
    from sng.training.config import load_config
    from sng.training.data import tokenizer_dir
    from sng.training.export import export, read_extra_files
    from sng.training.trainer import train
    folder = _write_folder(tmp_path / "tok", "qwen2")
    cfg = load_config(None, [*SMALL_TRAIN, f"train.out_dir={tmp_path / 'run'}",
                             f"train.tokenizer_dir={folder}"])
    assert tokenizer_dir(cfg) == str(folder)
    train(cfg)
    export(tmp_path / "run" / "last.pt", tmp_path / "m.pt")
    _, table = read_extra_files(tmp_path / "m.pt")
    assert table["pre_tokenizer"] == WS_PREFIX_RULE
    hf = HfTbtTokenizer.load(folder, table["max_tokens"])
    assert table == json.loads(json.dumps(hf.token_table()))
    text = "In 35 m (4 s), enter the roundabout and take the third exit. Then turn left."
    ids, _ = hf.encode([text])
    cpp_ids, _ = _runtime.TokenEncoder.FromJson(json.dumps(table)).Encode(text)
    assert np.array_equal(cpp_ids, ids[0])


def test_tokenizer_dir_defaults(tmp_path: Path) -> None:
    from sng.training.config import load_config
    from sng.training.data import tokenizer_dir
    from sng.training.trainer import train
    base = [*SMALL_TRAIN, f"train.out_dir={tmp_path / 'run'}"]
    assert tokenizer_dir(load_config(None, base)) == ""                # project tokenizer
    qwen = tmp_path / "qwen"
    qwen.mkdir()
    assert tokenizer_dir(load_config(None, [*base, f"train.init_qwen2={qwen}"])) == ""
    (qwen / "tokenizer.json").write_text("{}")
    assert tokenizer_dir(load_config(None, [*base, f"train.init_qwen2={qwen}"])) == str(qwen)
    with pytest.raises(ValueError, match="no tokenizer.json"):
        train(load_config(None, [*base, f"train.tokenizer_dir={tmp_path}"]))


def _qa_answers() -> list[str]:
    """Grounded SNG-QA answers (free text: punctuation, decimals, signs) of hand-made scenes."""
    from qa_scenes import SCENES, make_sample

    from sng.qa.facts import FactExtractor
    from sng.qa.grounded import GroundedAnnotator
    fx = FactExtractor()
    return [a for name, kw in sorted(SCENES.items()) for seed in range(3)
            for _, _, a in GroundedAnnotator(seed).annotate(name, fx(make_sample(**kw)))]


def test_free_text_through_the_table_equals_the_folder(hf_tok: HfTbtTokenizer) -> None:
    """SNG-QA answers: a table made over the TBT grammar and the answers encodes each answer to
    the folder's own ids (the whitespace-prefix rule holds for free text too)."""
    answers = _qa_answers()
    table = hf_tok.token_table(covering_tbts() + answers)
    big = HfTbtTokenizer(hf_tok.folder, 256)
    enc = TableEncoder({**table, "max_tokens": 256})
    ids, mask = big.encode(answers)
    for i, a in enumerate(answers):
        got_ids, got_mask = enc.encode(a)
        assert got_ids == ids[i].tolist() and got_mask == mask[i].tolist(), a
