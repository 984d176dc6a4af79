"""The project tokenizer: word-level, trained with ``tokenizers`` on the project's own text (TBT
sentences, SNG-QA answers), exported as a table that a runtime without a tokenizer library turns
into the same ids.

Pre-tokenization: the project's one text rule (``PRE_TOKENIZER_RULE``), implemented once in C++
(the SNG core's ``TbtTokens``, which the feature library's ``TokenEncoder`` calls for tables that
name the rule; ``pre_tokenize`` and ``TableEncoder`` wrap them), reproduced by the ``tokenizers``
pre-tokenizer of ``TbtTokenizer.train`` (tested equal on random text). The text must be
printable ASCII and whitespace; whitespace (space, \\t, \\n, \\v, \\f, \\r) separates; a word
is a letter followed by letters and digits, with a hyphen inside when a letter follows ("U-turn");
a number is digits with an optional ``.digits`` fraction ("2.5"); every other printable character
is a token of its own. Case is kept. ``detokenize`` is its inverse on canonical text (one space
between tokens, none before ``) , . : ; ! ? %``, none after ``(``, none around ``/``, a sign glued
to its number after punctuation: "(2.5, -0.3)"); every TBT sentence is canonical.

Tables exported before the text rule name ``SPLIT_CHARS_RULE`` (each of ``( ) , . :`` a word
wherever it occurs); they still load and cut TBT sentences exactly as the text rule does.

Each word maps to one id (a word-level model); a word not in the table is ``unk``. Encoding:
[bos] + ids, truncated so that [eos] fits in ``max_tokens``, then [eos], then ``pad`` up to
``max_tokens``; the mask is True on the non-pad positions.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from tokenizers import Regex, Tokenizer, models, pre_tokenizers, processors, trainers

from sng._features import TokenEncoder

PAD, UNK, BOS, EOS = "<pad>", "<unk>", "<bos>", "<eos>"
SPECIALS = (PAD, UNK, BOS, EOS)           # ids 0, 1, 2, 3 in this order
SPLIT_CHARS = "(),.:"
#: The project's one text rule (the C++ ``TokenEncoder.TextRule()``, ``sng.core.TbtTokens``).
PRE_TOKENIZER_RULE = ("sng-text-1: ascii; whitespace [ \\t\\n\\v\\f\\r] separates; a word is a "
                      "letter then letters or digits, a hyphen inside when a letter follows "
                      "(U-turn); a number is digits with an optional fraction .digits; every "
                      "other printable character is a token of its own; control characters "
                      "refused; case kept")
#: The rule of tables exported before the text rule (still loaded; equal on TBT sentences).
SPLIT_CHARS_RULE = ("ascii-only; split on ASCII whitespace [ \\t\\n\\v\\f\\r]; each of the "
                    "characters ( ) , . : is a word of its own wherever it occurs; case kept")
#: ``tokenizers`` regex of one token of the text rule (applied after whitespace is removed).
TEXT_TOKEN_REGEX = (r"[A-Za-z][A-Za-z0-9]*(?:-[A-Za-z][A-Za-z0-9]*)*"
                    r"|[0-9]+(?:\.[0-9]+)?|[^A-Za-z0-9]")
_SPLIT_CHARS_REGEX = r"[(),.:]"
#: The rule of tables exported from a byte-level BPE folder (sng/models/hf_tokenizer.py): the
#: whitespace before a word belongs to it, so the sentence-initial and the space-prefixed form of a
#: word are different table keys ("In", " In"), and punctuation stays inside its word (" m.").
WS_PREFIX_RULE = ("ascii-only; a word starts at the beginning of the text and at each ASCII "
                  "whitespace character [ \\t\\n\\v\\f\\r], which stays as the word's first "
                  "character; case kept")


def _rule_encoder(rule: str):
    """The C++ encoder (sng._features.TokenEncoder) of a table with no words and this rule."""
    if rule not in _RULE_ENCODERS:
        _RULE_ENCODERS[rule] = TokenEncoder.FromJson(json.dumps(
            {"max_tokens": 2, "bos": 0, "eos": 0, "pad": 0, "unk": 0, "pre_tokenizer": rule,
             "words": {}}))
    return _RULE_ENCODERS[rule]


_RULE_ENCODERS: dict = {}


def pre_tokenize(text: str) -> list[str]:
    """The text rule (see module docstring); ValueError for non-ASCII text or a control
    character. The C++ implementation (``TokenEncoder.PreTokenize`` = ``core.TbtTokens``)."""
    if not isinstance(text, str):
        raise ValueError(f"text: expected str, got {type(text).__name__}")
    return _rule_encoder(PRE_TOKENIZER_RULE).PreTokenize(text)


def detokenize(tokens: list[str]) -> str:
    """The canonical text of text-rule tokens (C++ ``TokenEncoder.Detokenize``); ValueError for
    an empty token or one with whitespace."""
    return TokenEncoder.Detokenize(list(tokens))


def canonical_text(text: str) -> str:
    """``detokenize(pre_tokenize(text))``: the text with canonical spacing."""
    return detokenize(pre_tokenize(text))


def split_chars_pre_tokenize(text: str) -> list[str]:
    """``SPLIT_CHARS_RULE`` (tables from before the text rule); ValueError for non-ASCII text."""
    if not isinstance(text, str):
        raise ValueError(f"text: expected str, got {type(text).__name__}")
    return _rule_encoder(SPLIT_CHARS_RULE).PreTokenize(text)


def ws_prefix_pre_tokenize(text: str) -> list[str]:
    """``WS_PREFIX_RULE``: "In 35 m." -> ["In", " 35", " m."]; ValueError for non-ASCII text."""
    if not isinstance(text, str):
        raise ValueError(f"text: expected str, got {type(text).__name__}")
    return _rule_encoder(WS_PREFIX_RULE).PreTokenize(text)


def _rule_of(tokenizer: Tokenizer) -> str:
    text = json.dumps(json.loads(tokenizer.to_str()).get("pre_tokenizer"))
    if json.dumps(TEXT_TOKEN_REGEX)[1:-1] in text:
        return PRE_TOKENIZER_RULE
    if json.dumps(_SPLIT_CHARS_REGEX)[1:-1] in text:
        return SPLIT_CHARS_RULE
    raise ValueError(f"tokenizer: pre_tokenizer {text[:200]} is neither the text rule nor the "
                     "split-character rule")


class TbtTokenizer:
    """A ``tokenizers`` word-level tokenizer with the project's pre-tokenization."""

    def __init__(self, tokenizer: Tokenizer, max_tokens: int) -> None:
        if max_tokens < 2:
            raise ValueError(f"max_tokens: {max_tokens} < 2 (bos and eos must fit)")
        self.tokenizer = tokenizer
        self.max_tokens = max_tokens
        self.ids = {name: tokenizer.token_to_id(name) for name in SPECIALS}
        if any(v is None for v in self.ids.values()):
            raise ValueError(f"tokenizer lacks special tokens: {self.ids}")
        #: the pre-tokenization rule: ``PRE_TOKENIZER_RULE`` for a tokenizer trained here,
        #: ``SPLIT_CHARS_RULE`` for one saved before the text rule (read from its pre_tokenizer)
        self.rule = _rule_of(tokenizer)
        tokenizer.enable_truncation(max_length=max_tokens)
        tokenizer.enable_padding(length=max_tokens, pad_id=self.ids[PAD], pad_token=PAD)

    @staticmethod
    def train(corpus: list[str], max_tokens: int = 32) -> TbtTokenizer:
        """Train on sentences (the vocabulary is every word that occurs in them)."""
        if not corpus:
            raise ValueError("corpus: empty")
        tok = Tokenizer(models.WordLevel(unk_token=UNK))
        tok.pre_tokenizer = pre_tokenizers.Sequence([
            pre_tokenizers.Split(Regex(r"[ \t\n\v\f\r]+"), behavior="removed"),
            pre_tokenizers.Split(Regex(TEXT_TOKEN_REGEX), behavior="isolated"),
        ])
        tok.train_from_iterator(corpus, trainers.WordLevelTrainer(
            vocab_size=1 << 20, min_frequency=1, special_tokens=list(SPECIALS),
            show_progress=False))
        bos, eos = tok.token_to_id(BOS), tok.token_to_id(EOS)
        tok.post_processor = processors.TemplateProcessing(
            single=f"{BOS} $A {EOS}", special_tokens=[(BOS, bos), (EOS, eos)])
        return TbtTokenizer(tok, max_tokens)

    @staticmethod
    def load(path: str | Path, max_tokens: int) -> TbtTokenizer:
        path = Path(path)
        if not path.is_file():
            raise ValueError(f"tokenizer file {str(path)!r}: does not exist")
        return TbtTokenizer(Tokenizer.from_file(str(path)), max_tokens)

    def save(self, path: str | Path) -> None:
        self.tokenizer.save(str(path))

    @property
    def vocab_size(self) -> int:
        return self.tokenizer.get_vocab_size()

    def encode(self, texts: list[str]) -> tuple[np.ndarray, np.ndarray]:
        """Sentences -> ids int64 (N, max_tokens), mask bool (N, max_tokens)."""
        check = pre_tokenize if self.rule == PRE_TOKENIZER_RULE else split_chars_pre_tokenize
        for t in texts:
            check(t)                 # same input rules as the table encoder
        encs = self.tokenizer.encode_batch(list(texts))
        ids = np.array([e.ids for e in encs], dtype=np.int64).reshape(len(texts), self.max_tokens)
        mask = np.array([e.attention_mask for e in encs], dtype=bool).reshape(ids.shape)
        return ids, mask

    def token_table(self) -> dict:
        """The ``token_table.json`` the runtime uses (see module docstring)."""
        vocab = self.tokenizer.get_vocab()
        words = {w: [i] for w, i in sorted(vocab.items(), key=lambda kv: kv[1])
                 if w not in SPECIALS}
        return {"max_tokens": self.max_tokens, "bos": self.ids[BOS], "eos": self.ids[EOS],
                "pad": self.ids[PAD], "unk": self.ids[UNK], "pre_tokenizer": self.rule,
                "words": words}


class TableEncoder:
    """Token ids from a token table: the C++ feature library's ``TokenEncoder`` (the encoder the
    runtime and the feature builder use), with list outputs.

    A table without ``pre_tokenizer`` (the oldest files) uses ``SPLIT_CHARS_RULE``, the rule they
    were made with; a rule the C++ encoder does not know is a ValueError (the runtime would refuse
    such a model file)."""

    def __init__(self, table: dict) -> None:
        for key in ("max_tokens", "bos", "eos", "pad", "unk", "words"):
            if key not in table:
                raise ValueError(f"token table: missing field {key!r}")
        self.table = table
        self._cpp = TokenEncoder.FromJson(json.dumps(
            {**table, "pre_tokenizer": table.get("pre_tokenizer", SPLIT_CHARS_RULE)}))

    @property
    def rule(self) -> str:
        return self._cpp.pre_tokenizer

    def encode(self, text: str) -> tuple[list[int], list[bool]]:
        if not isinstance(text, str):
            raise ValueError(f"text: expected str, got {type(text).__name__}")
        ids, mask = self._cpp.Encode(text)
        return ids.tolist(), mask.tolist()

    @staticmethod
    def from_json(path: str | Path) -> TableEncoder:
        return TableEncoder(json.loads(Path(path).read_text()))
