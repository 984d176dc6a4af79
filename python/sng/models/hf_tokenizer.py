"""TBT tokenizer from a user's local Hugging Face tokenizer folder (e.g. Qwen2.5's), for training
with pretrained weights, and its token table for the C++ runtime.

The folder holds ``tokenizer.json`` (and usually ``tokenizer_config.json`` naming the special
tokens); it is loaded with ``transformers.PreTrainedTokenizerFast``, never downloaded.

Ids of a sentence: [bos] + the tokenizer's ids without special tokens, cut to ``max_tokens`` - 1,
+ [eos], padded with pad to ``max_tokens`` (the framing of sng/models/tokenizer.py). Special
tokens: ``bos_token``/``eos_token``/``pad_token``/``unk_token`` of tokenizer_config.json; a folder
without a bos token (Qwen2.5) uses eos as bos, one without pad uses eos, one without unk uses pad
(a byte-level BPE never produces unk).

Table (``token_table``, the runtime's format, rule ``WS_PREFIX_RULE``): the runtime cuts a sentence
before each whitespace character, the whitespace staying in the word ("In 35 m (4 s)," -> "In",
" 35", " m", " (4", " s),"), and looks each word up. Byte-level BPE pre-tokenizers (GPT-2's,
Qwen2's regex) never join a single space (the only whitespace TBT text has) to what precedes it,
so a word's ids do not depend on its neighbours, and the sentence-initial form ("In") and the
space-prefixed one (" In") are separate keys. The export checks this instead of assuming it:
every word of ``covering_tbts()`` (all the words the TBT grammar can write) is encoded alone and
in its sentences, and any difference, or a word the tokenizer maps to unk, is a ValueError naming
the word.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from sng.models.tokenizer import WS_PREFIX_RULE, ws_prefix_pre_tokenize
from sng.training.tbt_corpus import covering_tbts

TOKENIZER_FILE = "tokenizer.json"


class HfTbtTokenizer:
    """A local HF tokenizer folder with the project's TBT framing and table export."""

    def __init__(self, folder: str | Path, max_tokens: int) -> None:
        # optional dependency (a user's local HF tokenizer folder only; not in requirements)
        from transformers import PreTrainedTokenizerFast
        folder = Path(folder)
        if not folder.is_dir():
            raise ValueError(f"tokenizer_dir {str(folder)!r}: not a directory")
        if not (folder / TOKENIZER_FILE).is_file():
            raise ValueError(f"tokenizer_dir {str(folder)!r}: no {TOKENIZER_FILE} (a fast "
                             "Hugging Face tokenizer file is needed)")
        if max_tokens < 2:
            raise ValueError(f"max_tokens: {max_tokens} < 2 (bos and eos must fit)")
        try:
            hf = PreTrainedTokenizerFast.from_pretrained(str(folder), local_files_only=True)
        except Exception as e:   # a broken file: name it
            raise ValueError(f"{str(folder / TOKENIZER_FILE)!r}: cannot be loaded ({e})") from e
        self.folder, self.hf, self.max_tokens = folder, hf, max_tokens
        eos = hf.eos_token_id
        if eos is None:
            raise ValueError(f"{str(folder / 'tokenizer_config.json')!r}: no eos_token (the TBT "
                             "framing needs one)")
        bos = hf.bos_token_id if hf.bos_token_id is not None else eos
        pad = hf.pad_token_id if hf.pad_token_id is not None else eos
        unk = hf.unk_token_id if hf.unk_token_id is not None else pad
        self.ids = {"bos": int(bos), "eos": int(eos), "pad": int(pad), "unk": int(unk)}
        self.has_unk = hf.unk_token_id is not None

    @staticmethod
    def load(folder: str | Path, max_tokens: int) -> HfTbtTokenizer:
        return HfTbtTokenizer(folder, max_tokens)

    @property
    def tokenizer(self):   # the ``tokenizers.Tokenizer`` inside (trainer stores ``to_str()``)
        return self.hf.backend_tokenizer

    @property
    def vocab_size(self) -> int:
        return len(self.hf)

    def save(self, path: str | Path) -> None:
        """Writes the folder's tokenizer.json (the file this tokenizer was loaded from) to path."""
        self.hf.backend_tokenizer.save(str(path))

    def raw_ids(self, texts: list[str]) -> list[list[int]]:
        """The tokenizer's own ids, no special tokens (ValueError for non-ASCII text)."""
        for t in texts:
            ws_prefix_pre_tokenize(t)
        return self.hf(list(texts), add_special_tokens=False)["input_ids"] if texts else []

    def encode(self, texts: list[str]) -> tuple[np.ndarray, np.ndarray]:
        """Sentences -> ids int64 (N, max_tokens), mask bool (N, max_tokens)."""
        L = self.max_tokens
        ids = np.full((len(texts), L), self.ids["pad"], dtype=np.int64)
        mask = np.zeros((len(texts), L), dtype=bool)
        for i, raw in enumerate(self.raw_ids(texts)):
            row = ([self.ids["bos"]] + list(raw))[:L - 1] + [self.ids["eos"]]
            ids[i, :len(row)] = row
            mask[i, :len(row)] = True
        return ids, mask

    def token_table(self, sentences: list[str] | None = None) -> dict:
        """The runtime's ``token_table.json`` for every word of ``sentences`` (default: every word
        the TBT grammar writes, ``covering_tbts()``); ValueError naming a word whose ids differ
        alone and in a sentence, or that the tokenizer maps to unk."""
        if sentences is None:
            sentences = covering_tbts()
        split = [ws_prefix_pre_tokenize(s) for s in sentences]
        distinct = sorted({w for ws in split for w in ws})
        words = dict(zip(distinct, self.raw_ids(distinct)))
        where = self.folder / TOKENIZER_FILE
        for word, ids in words.items():
            if not ids:
                raise ValueError(f"word {word!r}: {str(where)!r} encodes it to no ids")
            if self.has_unk and self.ids["unk"] in ids:
                raise ValueError(f"word {word!r}: {str(where)!r} maps it to unk "
                                 f"({self.hf.unk_token!r}); the table cannot encode it")
        for sentence, ws, got in zip(sentences, split, self.raw_ids(list(sentences))):
            want = [i for w in ws for i in words[w]]
            if want != list(got):
                bad = next((w for w in ws if not _contains(got, words[w])), ws[0] if ws else "")
                raise ValueError(
                    f"word {bad!r}: {str(where)!r} encodes it differently inside {sentence!r} "
                    f"(sentence ids {list(got)}, per-word ids {want}); its pre-tokenizer joins "
                    "across whitespace, which the runtime's table cannot reproduce")
        return {"max_tokens": self.max_tokens, **self.ids, "pre_tokenizer": WS_PREFIX_RULE,
                "words": {w: [int(i) for i in ids] for w, ids in words.items()},
                "source": {"tokenizer_dir": str(self.folder), "vocab_size": self.vocab_size}}


def _contains(seq: list[int], sub: list[int]) -> bool:
    n = len(sub)
    return any(list(seq[i:i + n]) == sub for i in range(len(seq) - n + 1))


def write_table(tokenizer_dir: str | Path, max_tokens: int, out: str | Path) -> dict:
    """Exports the folder's table to ``out`` (json) and returns it."""
    table = HfTbtTokenizer(tokenizer_dir, max_tokens).token_table()
    Path(out).write_text(json.dumps(table))
    return table
