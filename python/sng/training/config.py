"""Training configuration: YAML file + ``key.sub=value`` command-line overrides."""

from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Any

import yaml

from sng.models.config import NUM_WAYPOINTS, ModelConfig, preset

DEFAULTS: dict[str, Any] = {
    "model": {"preset": "tiny"},           # preset name + any ModelConfig field overrides
    "data": {
        "kind": "sng",                     # sng (world dataset) | synthetic
        # world dataset folder (manifest.json inside); relative = to the repo root
        "root": "data/sng-default",
        "num_workers": 1,                  # DataLoader worker processes
        "synthetic_train": 512,            # [samples] synthetic train split size
        "synthetic_val": 128,              # [samples] synthetic val split size
        "path_noise": True,                # SNG path noise in training (paper: heavy noise)
        "max_train_samples": 0,            # 0 = all
        "max_val_samples": 0,              # 0 = all
        "val_split": "val",                # split validated on each epoch (val | test | train)
        "val_filter": "all",               # all | junction: validate on samples tagged turn or
                                           # roundabout only (the junction validation split)
        "cache": True,                     # read decoded images + per-sample arrays from the
                                           # training cache (cache.py), built on first use
        "cache_dir": "",                   # cache root; "" = <data.root>/cache; relative = to
                                           # the repository root
        "cameras": ["front"],              # cameras cached (front | front_narrow | rear) besides
                                           # those the model reads (model.cameras, always cached)
        "nav_dropout": 0.0,                # [0, 1] share of training samples whose path or TBT
                                           # text (half each) is removed (navigation path_tbt
                                           # only): each part alone must steer the plan
        "balance": "none",                 # none | tags: draw samples balanced by maneuver tag
        "balance_power": 0.5,              # [0, 1] weight = count(class) ** -power (sampler.py):
                                           # 1 = every class equally often, 0.5 = by sqrt(count)
        "hold_at_red": False,              # training targets held before a red light's stop
                                           # line (world_data.hold_at_red_future; needs
                                           # model.lights); validation keeps the expert's
        "balance_first": [],               # tags ranked before the sampler's order (sampler.py),
                                           # e.g. [red_light]: a red-light sample at a turn is
                                           # drawn as red_light
        "extra_roots": [],                 # more world datasets whose train split joins the
                                           # training set (e.g. sng-eval onpolicy data:
                                           # DAgger); relative = to the repo root
        "extra_repeat": 1,                 # [-] times each extra train split is drawn per epoch
    },
    "qa": {
        # SNG-QA training (model.qa: true), python/sng/qa/README.md "The QA model"
        "root": "",                        # QA folder of data.root (sng-qa generate --out);
                                           # relative = to the repo root; "" = no QA training
        "types": ["plan", "navigation", "scene", "decision", "trajectory"],  # question types
        "plain_share": 0.2,                # [0, 1) share of training items without text: the
                                           # trajectory-only forward (the runtime's planning
                                           # contract) keeps being trained
        "trajectory_weight": 1.0,          # [-] weight of the trajectory L1 (units of the
                                           # output scale, ~0.1-0.5 once trained)
        "text_weight": 1.0,                # [-] weight of the answer cross-entropy (per token,
                                           # ln(vocab) ~ 7.7 at start, < 0.5 once trained);
                                           # SimLingo sums its language and action losses
                                           # unweighted, and at 1 the two are of one magnitude
    },
    "train": {
        "epochs": 10,
        "batch_size": 32,                  # per process
        "lr": 3.0e-4,                      # AdamW peak learning rate
        "weight_decay": 0.01,
        "warmup_ratio": 0.03,              # linear warm-up share of the cap's steps (epochs or
                                           # max_steps), then the schedule
        "schedule": "cosine",              # cosine: to 0 at the cap | plateau: constant, times
                                           # lr_factor after lr_patience epochs w/o improvement
        "lr_patience": 2,                  # [epochs] plateau schedule: epochs without improvement
                                           # of stop_metric before the LR is reduced
        "lr_factor": 0.5,                  # (0, 1) plateau schedule: LR multiplier per reduction
        "min_lr_ratio": 0.01,              # (0, 1] plateau schedule: LR floor as a share of lr
        "stop_metric": "l2_mean",          # validation metric of early stopping, best.pt and the
                                           # plateau schedule (lower is better except nav_route_
                                           # adherence and nav_success*)
        "patience": 0,                     # [epochs] stop after this many epochs without an
                                           # improvement of stop_metric (0 = run to the cap)
        "min_delta": 0.0,                  # [metric units] an improvement must beat the best by
                                           # more than this
        "grad_clip": 1.0,                  # [-] max global grad norm (0 = off)
        "pose_weights": [],                # [-] 8 weights of the plan's poses (0.5 s ... 4 s) in
                                           # the trajectory L1, scaled to mean 1; [] = equal.
                                           # [8, 4, 2.67, 2, 1.6, 1.33, 1.14, 1] (1 / t) weighs
                                           # every pose's error as a mean-speed error: the
                                           # first poses, the part a 2 Hz replan drives, count
                                           # as much as the last
        "seed": 0,
        "out_dir": "runs/sng_vla_tiny",    # relative: to the repository root (runs/ is ignored)
        "max_steps": 0,                    # stop after this many optimizer steps (0 = no limit)
        "resume": "",                      # checkpoint to resume from ("" = fresh start; "auto" =
                                           # <out_dir>/last.pt when it exists, else fresh)
        "checkpoint_every": 200,           # [steps] also write last.pt every this many steps
                                           # (0 = at epoch ends only)
        "nav_metrics": True,               # validation: sng.eval navigation metrics per epoch
        "init_from": "",                   # warm start (fresh runs only): a training checkpoint
                                           # (relative: to the repository root) of the same
                                           # arch and size whose weights are loaded; the
                                           # model's parameters it lacks keep their init (e.g.
                                           # a new input's encoder); same tokenizer required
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
    check_config(cfg)
    return cfg


# Validation metrics that train.stop_metric may name (plus nav_success_<maneuver>); those in
# HIGHER_IS_BETTER improve upwards, the others downwards.
STOP_METRICS = ("l1", "l2_mean", "l2_1s", "l2_2s", "l2_3s", "l2_4s", "left_route",
                "wrong_branch_rate", "nav_route_adherence", "nav_wrong_branch_rate",
                "nav_success_rate")
HIGHER_IS_BETTER = ("nav_route_adherence", "nav_success_rate")


def higher_is_better(metric: str) -> bool:
    return metric in HIGHER_IS_BETTER or metric.startswith("nav_success_")


def check_config(cfg: dict) -> None:
    """Range checks of the data and train sections; ValueError naming the key and value."""
    data, train = cfg["data"], cfg["train"]

    def need(ok: bool, key: str, value: Any, what: str) -> None:
        if not ok:
            raise ValueError(f"{key}: {value!r} {what}")
    need(data["kind"] in ("sng", "synthetic"), "data.kind", data["kind"],
         "is not one of sng, synthetic")
    need(data["val_filter"] in ("all", "junction"), "data.val_filter", data["val_filter"],
         "is not one of all, junction")
    need(data["balance"] in ("none", "tags"), "data.balance", data["balance"],
         "is not one of none, tags")
    need(0.0 <= float(data["balance_power"]) <= 1.0, "data.balance_power",
         data["balance_power"], "is outside [0, 1]")
    need(isinstance(data["cameras"], list) and len(data["cameras"]) > 0
         and "front" in data["cameras"], "data.cameras", data["cameras"],
         "must be a list holding front")
    need(0.0 <= float(data["nav_dropout"]) <= 1.0, "data.nav_dropout", data["nav_dropout"],
         "is outside [0, 1]")
    need(int(data["num_workers"]) >= 0, "data.num_workers", data["num_workers"], "is < 0")
    need(isinstance(data["extra_roots"], list)
         and all(isinstance(r, str) and r for r in data["extra_roots"]), "data.extra_roots",
         data["extra_roots"], "is not a list of dataset folders")
    need(isinstance(data["extra_repeat"], int) and not isinstance(data["extra_repeat"], bool)
         and data["extra_repeat"] >= 1, "data.extra_repeat", data["extra_repeat"],
         "is not an integer >= 1")
    qa = cfg["qa"]
    qa_on = bool(cfg["model"].get("qa", False))
    need(not (qa_on and data["extra_roots"]), "data.extra_roots", data["extra_roots"],
         "is for planning training (a QA run reads its own data)")
    need(qa_on == bool(qa["root"]), "qa.root", qa["root"],
         "must be set exactly when model.qa is true (model.qa="
         f"{cfg['model'].get('qa', False)!r})")
    need(not qa_on or data["kind"] == "sng", "data.kind", data["kind"],
         "must be sng for QA training (model.qa: true)")
    need(not qa_on or bool(data["cache"]), "data.cache", data["cache"],
         "must be true for QA training (the QA ids are joined through the training cache)")
    need(isinstance(qa["types"], list) and len(qa["types"]) > 0, "qa.types", qa["types"],
         "must be a non-empty list")
    need(0.0 <= float(qa["plain_share"]) < 1.0, "qa.plain_share", qa["plain_share"],
         "is outside [0, 1)")
    for key in ("trajectory_weight", "text_weight"):
        need(float(qa[key]) >= 0.0, f"qa.{key}", qa[key], "is < 0")
    need(int(train["epochs"]) >= 1, "train.epochs", train["epochs"], "is < 1")
    need(int(train["batch_size"]) >= 1, "train.batch_size", train["batch_size"], "is < 1")
    need(float(train["lr"]) >= 0, "train.lr", train["lr"], "is < 0")
    need(0.0 <= float(train["warmup_ratio"]) < 1.0, "train.warmup_ratio", train["warmup_ratio"],
         "is outside [0, 1)")
    need(train["schedule"] in ("cosine", "plateau"), "train.schedule", train["schedule"],
         "is not one of cosine, plateau")
    need(int(train["lr_patience"]) >= 1, "train.lr_patience", train["lr_patience"], "is < 1")
    need(0.0 < float(train["lr_factor"]) < 1.0, "train.lr_factor", train["lr_factor"],
         "is outside (0, 1)")
    need(0.0 < float(train["min_lr_ratio"]) <= 1.0, "train.min_lr_ratio",
         train["min_lr_ratio"], "is outside (0, 1]")
    need(int(train["patience"]) >= 0, "train.patience", train["patience"], "is < 0")
    need(float(train["min_delta"]) >= 0, "train.min_delta", train["min_delta"], "is < 0")
    need(int(train["checkpoint_every"]) >= 0, "train.checkpoint_every",
         train["checkpoint_every"], "is < 0")
    need(int(train["seed"]) >= 0, "train.seed", train["seed"], "is < 0")
    pose_w = train["pose_weights"]
    need(isinstance(pose_w, list) and (not pose_w or (
        len(pose_w) == NUM_WAYPOINTS and all(
            isinstance(w, (int, float)) and math.isfinite(w) and w >= 0 for w in pose_w)
        and sum(pose_w) > 0)),
         "train.pose_weights", pose_w,
         f"must be [] or {NUM_WAYPOINTS} finite weights >= 0, not all 0")
    metric = train["stop_metric"]
    need(metric in STOP_METRICS or str(metric).startswith("nav_success_"), "train.stop_metric",
         metric, f"is not one of {STOP_METRICS} or nav_success_<maneuver>")
    need(not str(metric).startswith("nav_") or bool(train["nav_metrics"]), "train.stop_metric",
         metric, "needs train.nav_metrics=true")


def model_config(cfg: dict) -> ModelConfig:
    fields = dict(cfg["model"])
    name = fields.pop("preset", "tiny")
    return preset(name, **fields)
