"""A model file with the shared model interface, for tests: a scripted stand-in module saved
with the extra files an exported model carries (metadata.json with its path sampling and image
preprocessing, token_table.json with the text rule), as sng.eval.model_planner reads them."""

from __future__ import annotations

import json
from pathlib import Path

import torch

from sng.models.tokenizer import PRE_TOKENIZER_RULE

METADATA = {"format_version": 1, "name": "stand_in", "path": {"num_points": 4, "spacing_m": 10.0},
            "image_preprocessing": {"width": 32, "height": 16, "channel_order": "RGB",
                                    "mean": [0.5] * 3, "std": [0.25] * 3,
                                    "interpolation": "area", "scale": 1 / 255, "layout": "CHW"}}


def export_stand_in(path: Path, module: torch.nn.Module, words: dict[str, list[int]]) -> None:
    """Script ``module`` (forward(tbt_ids, tbt_mask, path, path_mask, command, image, ego) ->
    (B, 8, 3)) and save it at ``path`` with METADATA and a 32-token table of ``words``."""
    table = {"max_tokens": 32, "bos": 1, "eos": 2, "pad": 0, "unk": 3,
             "pre_tokenizer": PRE_TOKENIZER_RULE, "words": words}
    torch.jit.save(torch.jit.script(module), str(path),
                   _extra_files={"metadata.json": json.dumps(METADATA),
                                 "token_table.json": json.dumps(table)})
