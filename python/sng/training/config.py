"""Training configuration: YAML file + ``key.sub=value`` command-line overrides."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import yaml

from sng.models.config import ModelConfig, preset

DEFAULTS: dict[str, Any] = {
    "model": {"preset": "tiny"},           # preset name + any ModelConfig field overrides
    "data": {
        "kind": "sng",                     # sng (world dataset) | synthetic
        "root": "data/sng-default",  # world dataset folder (manifest.json inside); relative = to the repo root
        "num_workers": 1,                  # DataLoader worker processes
        "synthetic_train": 512,            # [samples] synthetic train split size
        "synthetic_val": 128,              # [samples] synthetic val split size
        "path_noise": True,                # SNG path noise in training (paper: heavy noise)
        "max_train_samples": 0,            # 0 = all
        "max_val_samples": 0,              # 0 = all
        "val_split": "val",                # split validated on each epoch (val | test | train)
    },
    "train": {
        "epochs": 10,
        "batch_size": 32,                  # per process
        "lr": 3.0e-4,                      # AdamW peak learning rate
        "weight_decay": 0.01,
        "warmup_ratio": 0.03,              # linear warm-up share of all steps, then cosine to 0
        "grad_clip": 1.0,                  # [-] max global grad norm (0 = off)
        "seed": 0,
        "out_dir": "runs/sng_vla_tiny",    # relative: to the repository root (runs/ is ignored)
        "max_steps": 0,                    # stop after this many optimizer steps (0 = no limit)
        "resume": "",                      # checkpoint to resume from ("" = fresh start)
        "init_qwen2": "",                  # local HF Qwen2/Qwen2.5 folder -> decoder weights
        "init_siglip": "",                 # local HF SigLIP folder -> vision tower weights
        "tokenizer_dir": "",               # local HF tokenizer folder (tokenizer.json) for the TBT
                                           # text; "" = init_qwen2's folder when it holds a
                                           # tokenizer.json, else the project-trained tokenizer
        "threads": 0,                      # torch CPU threads per process (0 = torch default)
        "log_every": 20,                   # [steps] train-loss rows in train.csv / TensorBoard
        "progress": True,                  # tqdm progress bar (rank 0)
    },
}


def _set(cfg: dict, dotted: str, value: Any) -> None:
    keys = dotted.split(".")
    node = cfg
    for key in keys[:-1]:
        if not isinstance(node.get(key, {}), dict):
            raise ValueError(f"override {dotted}: {key} is not a section")
        node = node.setdefault(key, {})
    node[keys[-1]] = value


def load_config(path: str | Path | None, overrides: list[str] = ()) -> dict:
    """Defaults <- YAML file <- overrides ("train.epochs=3", values parsed as YAML)."""
    cfg = copy.deepcopy(DEFAULTS)
    if path:
        path = Path(path)
        if not path.is_file():
            raise ValueError(f"config file {str(path)!r}: does not exist")
        loaded = yaml.safe_load(path.read_text()) or {}
        if not isinstance(loaded, dict):
            raise ValueError(f"config file {str(path)!r}: top level must be a mapping")
        for section, values in loaded.items():
            if section not in DEFAULTS:
                raise ValueError(f"config file {str(path)!r}: unknown section {section!r}")
            if section == "model":
                cfg["model"].update(values or {})
            else:
                unknown = set(values or {}) - set(DEFAULTS[section])
                if unknown:
                    raise ValueError(f"config file {str(path)!r}: unknown {section} keys "
                                     f"{sorted(unknown)}")
                cfg[section].update(values or {})
    for item in overrides:
        if "=" not in item:
            raise ValueError(f"override {item!r}: expected key.sub=value")
        key, raw = item.split("=", 1)
        section = key.split(".")[0]
        if section not in DEFAULTS:
            raise ValueError(f"override {item!r}: unknown section {section!r}")
        if section != "model" and key.split(".", 1)[-1] not in DEFAULTS[section]:
            raise ValueError(f"override {item!r}: unknown key")
        _set(cfg, key, yaml.safe_load(raw))
    model_config(cfg)   # validates the model section early
    return cfg


def model_config(cfg: dict) -> ModelConfig:
    fields = dict(cfg["model"])
    name = fields.pop("preset", "tiny")
    return preset(name, **fields)
