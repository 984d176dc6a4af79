"""The text an SNG-VLA in QA mode reads and writes (``ModelConfig.qa``, python/sng/qa/README.md
"The QA model").

The model reads the TBT sentence in its navigation segment (F_T), so the question it is given is
the QA question without the navigation preamble ``"The current navigation information is: <TBT> "``
that ``phrases.QUESTIONS`` put before the question of the plan, navigation and decision types:
``prompt_text(question, tbt_text)``. The text segment is ``[bos] prompt [eos] [bos] answer [eos]``
(``text_ids``); the answer's tokens and its [eos] are the LM targets, the prompt is masked.

``runtime_prompt(qtype)``: the prompt the C++ runtime asks (the first question of the type,
preamble removed), written into the exported metadata (``qa.prompts``).
"""

from __future__ import annotations

from sng.qa import phrases as P

NAV_PREAMBLE = "The current navigation information is: "


def prompt_text(question: str, tbt_text: str) -> str:
    """The question without its navigation preamble (the model reads the TBT as F_T)."""
    head = NAV_PREAMBLE + tbt_text
    if question.startswith(head):
        rest = question[len(head):].strip()
        if not rest:
            raise ValueError(f"question {question!r}: nothing after the navigation preamble")
        return rest
    if question.startswith(NAV_PREAMBLE):
        raise ValueError(f"question {question!r}: its navigation text differs from the "
                         f"sample's TBT {tbt_text!r}")
    return question


def runtime_prompt(qtype: str) -> str:
    """The prompt of question type ``qtype`` that the runtime asks (its first question)."""
    if qtype not in P.QUESTIONS:
        raise ValueError(f"question type {qtype!r}: unknown; known: {P.QUESTION_TYPES}")
    return prompt_text(P.QUESTIONS[qtype][0].replace("{tbt}", "X."), "X.")


def runtime_prompts() -> dict[str, str]:
    return {t: runtime_prompt(t) for t in P.QUESTION_TYPES}


TEXT_ENCODER_TOKENS = 1024   # [-] the encoder's length for QA text (longer text is an error)


class TextEncoder:
    """``[bos] words [eos]`` ids of QA text under a model's token table (the table's words,
    specials and text rule; its ``max_tokens`` is the TBT segment's and is not used here)."""

    def __init__(self, table: dict) -> None:
        from sng.models.tokenizer import PRE_TOKENIZER_RULE, TableEncoder
        if table.get("pre_tokenizer") != PRE_TOKENIZER_RULE:
            raise ValueError(f"token table: pre_tokenizer {table.get('pre_tokenizer')!r}; QA text "
                             "needs the project's text rule (a word-level table, "
                             "sng.models.tokenizer.PRE_TOKENIZER_RULE)")
        self.table = table
        self.unk, self.eos = int(table["unk"]), int(table["eos"])
        self._enc = TableEncoder({**table, "max_tokens": TEXT_ENCODER_TOKENS})

    def __call__(self, text: str, max_tokens: int) -> list[int]:
        """ValueError when the text needs more than ``max_tokens`` ids or holds a word the table
        lacks (it would be ``unk``)."""
        ids, mask = self._enc.encode(text)
        ids = ids[:sum(mask)]
        if ids[-1] != self.eos or len(ids) > max_tokens:
            raise ValueError(f"text {text[:60]!r}: more than {max_tokens} tokens")
        if self.unk in ids:
            from sng.models.tokenizer import pre_tokenize
            words = [w for w in pre_tokenize(text) if w not in self.table["words"]]
            raise ValueError(f"text {text[:60]!r}: words not in the token table: {words[:5]}")
        return ids
