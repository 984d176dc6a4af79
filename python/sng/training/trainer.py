"""The training loop: AdamW + warm-up and a cosine or plateau schedule, early stopping on a
validation metric, bf16 autocast on GPU, DistributedDataParallel under torchrun (gloo on CPU,
nccl on GPU), checkpoints that carry their config, resume after a kill at any moment,
TensorBoard + CSV + loss-curve PNG, validation every epoch (loss, L2, route leaving and the
sng.eval navigation metrics).

Resume (``train.resume=auto`` or a path; the models README "Training to a plateau, resume"):
``last.pt`` is written atomically (tmp + os.replace) every ``train.checkpoint_every`` steps and
at every epoch end; it carries model, optimizer, scheduler, the plateau and early-stopping state,
the RNG states, epoch, step, the batch position in the epoch and the validation history. The
batches of an epoch are a function of (seed, epoch) (sampler.py), each sample's path noise of
(seed, epoch, sample) (data.py) and torch's RNG is re-seeded from (seed, rank, step) before each
step, so a run killed and resumed from its last checkpoint computes what an uninterrupted run
computes from that step on.
"""

from __future__ import annotations

import csv
import json
import math
import os
import random
import signal
import time
from contextlib import nullcontext
from pathlib import Path
from typing import Any, Self

import numpy as np
import torch
import torch.distributed as dist
from torch.nn.parallel import DistributedDataParallel
from torch.utils.data import DataLoader, Dataset
from tqdm import tqdm

import sng
from sng.eval.navigation import aggregate_navigation, navigation_following
from sng.models import ModelConfig, build_model, input_names
from sng.models.pretrained import load_qwen2, load_siglip
from sng.training import data as training_data
from sng.training import metrics, qa_data
from sng.training.config import higher_is_better, model_config
from sng.training.qa_data import qa_losses
from sng.training.sampler import EpochBatchSampler, balance_weights
from sng.training.synthetic import SYNTHETIC_CORPUS, SyntheticDataset

CHECKPOINT_FORMAT = "sng-checkpoint-1"


def run_dir(out_dir: str | Path) -> Path:
    """A relative train.out_dir is relative to the repository root (its runs/ is git-ignored)."""
    return sng.repo_path(out_dir)


def seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed % (1 << 32))
    torch.manual_seed(seed)


def step_seed(seed: int, rank: int, step: int) -> int:
    """torch's seed for optimizer step ``step`` of ``rank`` (model-side randomness: state
    dropout); a function of the step only, so that resuming does not change it."""
    return int(np.random.SeedSequence([int(seed), int(rank), int(step)]).generate_state(
        1, np.uint64)[0] >> 1)


class _PositionKeyed(Dataset):
    """A dataset indexed by position, read with the sampler's (position, epoch) keys."""

    def __init__(self, base: Dataset) -> None:
        self.base = base

    def __len__(self) -> int:
        return len(self.base)

    def __getitem__(self, key: int | tuple[int, int]) -> Any:
        return self.base[key[0] if isinstance(key, tuple) else key]


def build_datasets(cfg: dict, mcfg: ModelConfig, rank: int = 0,
                   world: int = 1) -> tuple[Dataset, Dataset, Any, str]:
    """(train, val, tokenizer or None, data hash) for ``cfg["data"]["kind"]``. Train items are
    read with (position, epoch) keys."""
    data = cfg["data"]
    if data["kind"] == "synthetic":
        if data["balance"] != "none":
            raise ValueError(f"data.balance: {data['balance']!r} needs data.kind=sng (tags)")
        if data["val_filter"] != "all":
            raise ValueError(f"data.val_filter: {data['val_filter']!r} needs data.kind=sng")
        seed = cfg["train"]["seed"]
        tokenizer = training_data.tbt_tokenizer(cfg, mcfg, list(SYNTHETIC_CORPUS))
        return (_PositionKeyed(SyntheticDataset(mcfg, data["synthetic_train"], seed)),
                SyntheticDataset(mcfg, data["synthetic_val"], seed + 1_000_003), tokenizer,
                f"synthetic:{data['synthetic_train']}:{data['synthetic_val']}:{seed}")
    if data["kind"] == "sng":
        build = qa_data.build if mcfg.qa else training_data.build
        if world > 1 and data["cache"]:
            if rank == 0:
                build(cfg, mcfg, prepare_cache=True)
            dist.barrier()
        return build(cfg, mcfg, prepare_cache=world == 1)
    raise ValueError(f"data.kind: {data['kind']!r} is not one of sng, synthetic")


def lr_factor(step: int, total: int, warmup_ratio: float) -> float:
    """Linear warm-up over warmup_ratio * total steps, then cosine from 1 to 0."""
    warm = max(1, int(round(warmup_ratio * total)))
    if step < warm:
        return (step + 1) / warm
    progress = min(1.0, (step - warm) / max(1, total - warm))
    return 0.5 * (1.0 + math.cos(math.pi * progress))


class LrSchedule:
    """The LR factor per step (``LambdaLR``). ``cosine``: ``lr_factor`` over the cap's steps.
    ``plateau``: the same linear warm-up, then ``scale``, which ``epoch_end`` multiplies by
    ``factor`` (down to ``min_ratio``) after ``patience`` epochs without improvement."""

    def __init__(self, kind: str, total: int, warmup_ratio: float, factor: float = 0.5,
                 patience: int = 2, min_ratio: float = 0.01) -> None:
        self.kind, self.total, self.warmup_ratio = kind, total, warmup_ratio
        self.factor, self.patience, self.min_ratio = factor, patience, min_ratio
        self.scale, self.bad_epochs = 1.0, 0

    def __call__(self, step: int) -> float:
        if self.kind == "cosine":
            return lr_factor(step, self.total, self.warmup_ratio)
        warm = max(1, round(self.warmup_ratio * self.total))
        return self.scale * min(1.0, (step + 1) / warm)

    def epoch_end(self, improved: bool) -> bool:
        """Plateau bookkeeping after a validated epoch; True when the LR was reduced."""
        if self.kind != "plateau":
            return False
        self.bad_epochs = 0 if improved else self.bad_epochs + 1
        if self.bad_epochs >= self.patience and self.scale > self.min_ratio:
            self.scale = max(self.min_ratio, self.scale * self.factor)
            self.bad_epochs = 0
            return True
        return False

    def state_dict(self) -> dict:
        return {"scale": self.scale, "bad_epochs": self.bad_epochs}

    def load_state_dict(self, state: dict) -> None:
        self.scale, self.bad_epochs = float(state["scale"]), int(state["bad_epochs"])


def model_inputs(batch: dict[str, torch.Tensor], device: torch.device,
                 cfg: ModelConfig) -> dict[str, torch.Tensor]:
    """The forward inputs of ``cfg``'s model (input_names) from a batch, on ``device``."""
    missing = [k for k in input_names(cfg) if k not in batch]
    if missing:
        raise ValueError(f"batch lacks model inputs {missing} (model.cameras={cfg.cameras}: "
                         "does the dataset carry those cameras?)")
    return {k: batch[k].to(device, non_blocking=True) for k in input_names(cfg)}


def l1_loss(pred: torch.Tensor, target: torch.Tensor,
            pose_weights: torch.Tensor | None = None) -> torch.Tensor:
    """Mean absolute error of (B, T, 3) plans; ``pose_weights`` (T,) weighs each pose's error
    (scaled to mean 1, so the loss keeps its magnitude; None = equal)."""
    err = (pred.float() - target.float()).abs()
    if pose_weights is None:
        return err.mean()
    w = pose_weights.to(err.device, torch.float32)
    return (err * (w / w.mean())[None, :, None]).mean()


def pose_weight_tensor(tcfg: dict) -> torch.Tensor | None:
    """``train.pose_weights`` as a tensor, None when unset (validated by config.check_config)."""
    return torch.tensor(tcfg["pose_weights"], dtype=torch.float32) if tcfg["pose_weights"] else None


class QaObjective(torch.nn.Module):
    """The QA model's teacher-forced pass (``SngVla.qa_forward``) as a module's forward, so that
    DistributedDataParallel wraps it as it wraps the planning forward."""

    def __init__(self, model: torch.nn.Module) -> None:
        super().__init__()
        self.model = model

    def forward(self, text_ids: torch.Tensor, text_valid: torch.Tensor,
                **inputs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self.model.qa_forward(text_ids, text_valid, **inputs)


def qa_step_loss(net: torch.nn.Module, batch: dict, device: torch.device, cfg: ModelConfig,
                 weights: tuple[float, float], pose_weights: torch.Tensor | None = None
                 ) -> tuple[torch.Tensor, dict[str, float]]:
    """weights[0] x trajectory L1 (poses weighed by ``pose_weights``) + weights[1] x answer
    cross-entropy of one batch."""
    text_ids = batch["text_ids"].to(device)
    traj, logits = net(text_ids, batch["text_valid"].to(device),
                       **model_inputs(batch, device, cfg))
    l1 = l1_loss(traj, batch["future"].to(device), pose_weights)
    ce, n, correct = qa_losses(logits, text_ids, batch["answer_mask"].to(device))
    loss = weights[0] * l1 + weights[1] * ce
    return loss, {"traj_l1": l1.item(), "text_ce": ce.item(),
                  "text_token_acc": (correct / n).item() if int(n) else float("nan"),
                  "n_pred": len(traj)}


def navigation_row(agg: dict, prefix: str = "nav_") -> dict[str, float]:
    """``sng.eval.navigation.aggregate_navigation`` flattened for a CSV row."""
    row = {f"{prefix}route_adherence": agg["route_adherence"],
           f"{prefix}wrong_branch_rate": agg["wrong_branch_rate"],
           f"{prefix}branches_decided": float(agg["branches_decided"]),
           f"{prefix}success_rate": agg["success_rate"]}
    for name, v in agg["success_by_maneuver"].items():
        row[f"{prefix}success_{name}"] = v["success_rate"]
        row[f"{prefix}n_{name}"] = float(v["n"])
    return row


def navigation_metrics(split: Any, positions: list[int], plans: np.ndarray) -> dict[str, float]:
    """sng.eval navigation metrics of ego-frame plans (n, 8, 3) for split positions."""
    results = [navigation_following(split.scene(i), plan) for i, plan in zip(positions, plans)]
    return navigation_row(aggregate_navigation(results))


def expert_navigation(split: Any) -> dict[str, float]:
    """The same metrics for the expert's own future (a reference for the split)."""
    results = []
    for i in range(len(split)):
        scene = split.scene(i)
        results.append(navigation_following(scene, scene.expert))
    return navigation_row(aggregate_navigation(results), prefix="expert_nav_")


@torch.no_grad()
def evaluate(model: torch.nn.Module, loader: DataLoader, device: torch.device,
             autocast: Any, nav: bool = True) -> dict[str, float]:
    """Validation: L1, metrics.summarize (L2 1-4 s, route leaving, wrong-branch at tagged
    junctions) and, when ``nav`` and the split has scenes, the navigation metrics."""
    model.eval()
    sums: dict[str, float] = {}
    count, loss_sum = 0, 0.0
    positions: list[int] = []
    plans: list[np.ndarray] = []
    for batch in loader:
        with autocast():
            pred = model(**model_inputs(batch, device, model.cfg)).float()
        target = batch["future"].to(device)
        loss_sum += l1_loss(pred, target).item() * len(target)
        cpu_batch = {k: v for k, v in batch.items() if k in ("future", "route_ego", "junction")}
        for k, v in metrics.summarize(pred.cpu(), cpu_batch).items():
            sums[k] = sums.get(k, 0.0) + float(v.sum())
        count += len(target)
        if nav and "index" in batch:
            positions.extend(int(i) for i in batch["index"])
            plans.append(pred.double().cpu().numpy())
    out = metrics.finalize(sums, count)
    out["l1"] = loss_sum / max(count, 1)
    if getattr(model.cfg, "qa", False):
        out.update(evaluate_qa(model, loader, device, autocast))
    if positions:
        out.update(navigation_metrics(loader.dataset, positions, np.concatenate(plans)))
    model.train()
    return out


@torch.no_grad()
def evaluate_qa(model: torch.nn.Module, loader: DataLoader, device: torch.device,
                autocast: Any) -> dict[str, float]:
    """QA validation (teacher-forced, each sample with its fixed pair): answer cross-entropy
    ``qa_ce`` and greedy token accuracy ``qa_token_acc`` over all answer tokens and per type
    (``qa_ce_<type>``), and the trajectory read after the text (``qa_l1``, ``qa_l2_mean``)."""
    model.eval()
    types = loader.dataset.qa.types
    ce_sum = {t: 0.0 for t in ("all", *types)}
    n_sum = {t: 0 for t in ce_sum}
    ok_sum = {t: 0 for t in ce_sum}
    l1_sum, l2_sum, count = 0.0, 0.0, 0
    for batch in loader:
        text_ids = batch["text_ids"].to(device)
        with autocast():
            traj, logits = model.qa_forward(text_ids, batch["text_valid"].to(device),
                                            **model_inputs(batch, device, model.cfg))
        target = batch["future"].to(device)
        l1_sum += l1_loss(traj, target).item() * len(target)
        l2_sum += float(torch.linalg.norm(traj.float()[..., :2] - target[..., :2], dim=-1)
                        .mean(-1).sum())
        count += len(target)
        mask = batch["answer_mask"].to(device)
        kinds = batch["qa_type"].to(device)
        for t, name in [(None, "all"), *enumerate(types)]:
            m = mask if t is None else mask & (kinds == t)[:, None]
            ce, n, ok = qa_losses(logits, text_ids, m)
            ce_sum[name] += ce.item() * int(n)
            n_sum[name] += int(n)
            ok_sum[name] += int(ok)
    model.train()
    out = {"qa_l1": l1_sum / max(count, 1), "qa_l2_mean": l2_sum / max(count, 1)}
    for name in ce_sum:
        suffix = "" if name == "all" else f"_{name}"
        if n_sum[name]:
            out[f"qa_ce{suffix}"] = ce_sum[name] / n_sum[name]
            out[f"qa_token_acc{suffix}"] = ok_sum[name] / n_sum[name]
    return out


def save_checkpoint(path: Path, **payload: Any) -> None:
    """torch.save to ``<path>.tmp``, fsync, os.replace: ``path`` is always a whole file."""
    tmp = path.with_suffix(".tmp")
    with open(tmp, "wb") as f:
        torch.save({"format": CHECKPOINT_FORMAT, **payload}, f)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def load_checkpoint(path: str | Path) -> dict:
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"checkpoint {str(path)!r}: does not exist")
    ckpt = torch.load(path, map_location="cpu", weights_only=False)
    if not isinstance(ckpt, dict) or ckpt.get("format") != CHECKPOINT_FORMAT:
        raise ValueError(f"checkpoint {str(path)!r}: not a {CHECKPOINT_FORMAT} file")
    return ckpt


def init_from_checkpoint(model: torch.nn.Module, path: str | Path,
                         token_table: dict | None) -> list[str]:
    """Load the weights of training checkpoint ``path`` into ``model`` (train.init_from); the
    model's parameters the checkpoint lacks keep their initialisation and are returned. Raises
    ValueError naming the checkpoint when it holds a parameter the model lacks or of another
    shape, or when its token table differs from this run's (token ids would change meaning)."""
    ckpt = load_checkpoint(path)
    src, own = ckpt["model"], model.state_dict()
    extra = sorted(set(src) - set(own))
    shape = sorted(k for k in set(src) & set(own) if tuple(src[k].shape) != tuple(own[k].shape))
    if extra or shape:
        raise ValueError(f"train.init_from {str(path)!r}: parameters the model lacks {extra[:5]}"
                         f", of another shape {shape[:5]} (another arch or size?)")
    if token_table is not None and ckpt.get("token_table") not in (None, token_table):
        raise ValueError(f"train.init_from {str(path)!r}: its token table differs from this "
                         "run's (trained on other data or another tokenizer)")
    missing = sorted(set(own) - set(src))
    model.load_state_dict({**own, **src})
    return missing


def resume_path(tcfg: dict, out_dir: Path) -> Path | None:
    """The checkpoint ``train.resume`` names: "" none, "auto" <out_dir>/last.pt if present."""
    value = str(tcfg["resume"] or "")
    if not value:
        return None
    if value == "auto":
        last = out_dir / "last.pt"
        return last if last.is_file() else None
    return sng.repo_path(value)


def rng_states() -> dict:
    states = {"torch": torch.get_rng_state(), "numpy": np.random.get_state(),
              "python": random.getstate()}
    if torch.cuda.is_available():
        states["cuda"] = torch.cuda.get_rng_state_all()
    return states


def set_rng_states(states: dict) -> None:
    torch.set_rng_state(states["torch"])
    np.random.set_state(states["numpy"])
    random.setstate(states["python"])
    if "cuda" in states and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(states["cuda"])


def plot_curves(out_dir: Path) -> None:
    """loss_curve.png from train.csv and val.csv."""
    import matplotlib  # optional heavy dependency (~0.5 s): imported where a figure is drawn
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    def read(name: str) -> list[dict]:
        p = out_dir / name
        return list(csv.DictReader(p.open())) if p.exists() else []
    train, val = read("train.csv"), read("val.csv")
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    if train:
        ax[0].plot([int(r["step"]) for r in train], [float(r["loss"]) for r in train],
                   label="train L1")
    if val:
        ax[0].plot([int(r["step"]) for r in val], [float(r["l1"]) for r in val], "o-",
                   label="val L1")
        ax[1].plot([int(r["epoch"]) for r in val], [float(r["l2_mean"]) for r in val], "o-",
                   label="val L2 mean [m]")
        ax[1].plot([int(r["epoch"]) for r in val], [float(r["wrong_branch_rate"]) for r in val],
                   "s-", label="wrong-branch rate")
        if "nav_wrong_branch_rate" in val[0]:
            ax[1].plot([int(r["epoch"]) for r in val],
                       [float(r["nav_wrong_branch_rate"]) for r in val], "^-",
                       label="nav wrong-branch rate")
    for a, title in zip(ax, ("loss", "validation")):
        a.set_title(title)
        a.legend()
        a.grid(True, alpha=0.3)
    ax[0].set_xlabel("step")
    ax[1].set_xlabel("epoch")
    fig.tight_layout()
    fig.savefig(out_dir / "loss_curve.png", dpi=80)
    plt.close(fig)


def _append_csv(path: Path, row: dict) -> None:
    """Append a row; the first row's keys are the header (later extra keys are dropped)."""
    new = not path.exists()
    fields = list(row)
    if not new:
        with path.open() as f:
            fields = next(csv.reader(f), fields)
    with path.open("a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore", restval="")
        if new:
            w.writeheader()
        w.writerow(row)


def _rewrite_logs(out_dir: Path, step: int, history: list[dict]) -> None:
    """On resume: drop train.csv rows after the checkpoint's step, rewrite val.csv from the
    checkpoint's history (rows logged after the checkpoint belong to the lost part)."""
    train_csv = out_dir / "train.csv"
    if train_csv.exists():
        rows = [r for r in csv.DictReader(train_csv.open()) if int(r["step"]) <= step]
        train_csv.unlink()
        for r in rows:
            _append_csv(train_csv, r)
    val_csv = out_dir / "val.csv"
    val_csv.unlink(missing_ok=True)
    for r in history:
        _append_csv(val_csv, r)


def _val_line(epoch: int, step: int, val: dict, rate: float, lr: float) -> str:
    line = (f"[val] epoch {epoch} step {step} l1 {val['l1']:.3f} l2 {val['l2_mean']:.3f} m "
            f"(4 s {val['l2_4s']:.2f} m) left-route {val['left_route']:.3f} wrong-branch "
            f"{val['wrong_branch_rate']:.3f}")
    if "nav_route_adherence" in val:
        per = " ".join(f"{k[len('nav_success_'):]} {v:.2f}" for k, v in val.items()
                       if k.startswith("nav_success_") and k != "nav_success_rate")
        line += (f" | nav: adherence {val['nav_route_adherence']:.3f} wrong-branch "
                 f"{val['nav_wrong_branch_rate']:.3f} of {int(val['nav_branches_decided'])} "
                 f"decided, success {val['nav_success_rate']:.3f} ({per})")
    if "qa_ce" in val:
        line += (f" | qa: answer ce {val['qa_ce']:.3f} token-acc {val['qa_token_acc']:.3f}, "
                 f"l2 after the text {val['qa_l2_mean']:.3f} m")
    return line + f" | lr {lr:.2e}, {rate:.1f} samples/s"


class _Stop:
    """SIGTERM (a scheduler's pre-emption) -> stop after the current step with a checkpoint."""

    def __init__(self) -> None:
        self.requested = False
        self._old = None

    def __enter__(self) -> Self:
        try:
            self._old = signal.signal(signal.SIGTERM, self._handle)
        except ValueError:          # not the main thread: leave signals alone
            self._old = None
        return self

    def _handle(self, *_: Any) -> None:
        self.requested = True

    def __exit__(self, *_: object) -> None:
        if self._old is not None:
            signal.signal(signal.SIGTERM, self._old)


def train(cfg: dict) -> dict:
    """Run training as configured; returns {"checkpoint": last.pt, "best": best.pt or "",
    "val": last metrics, "stop_reason": max_epochs | max_steps | plateau | signal, ...}."""
    with _Stop() as stop:
        return _train(cfg, stop)


def _train(cfg: dict, stop: _Stop) -> dict:
    world = int(os.environ.get("WORLD_SIZE", "1"))
    rank = int(os.environ.get("RANK", "0"))
    local_rank = int(os.environ.get("LOCAL_RANK", "0"))
    use_cuda = torch.cuda.is_available()
    if world > 1:
        dist.init_process_group(backend="nccl" if use_cuda else "gloo")
    device = torch.device(f"cuda:{local_rank}" if use_cuda else "cpu")
    if use_cuda:
        torch.cuda.set_device(device)
    tcfg, dcfg = cfg["train"], cfg["data"]
    if tcfg["threads"]:
        torch.set_num_threads(int(tcfg["threads"]))
    seed = int(tcfg["seed"])
    seed_everything(seed + rank)
    out_dir = run_dir(tcfg["out_dir"])
    main = rank == 0
    mcfg = model_config(cfg)
    train_ds, val_ds, tokenizer, data_hash = build_datasets(cfg, mcfg, rank, world)
    if tokenizer is not None and tokenizer.vocab_size > mcfg.decoder.vocab_size:
        raise ValueError(f"model.decoder.vocab_size={mcfg.decoder.vocab_size} is smaller than the "
                         f"tokenizer's vocabulary {tokenizer.vocab_size}")
    model = build_model(mcfg)
    for key, loader, part in (("init_qwen2", load_qwen2, "decoder"),
                              ("init_siglip", load_siglip, "vision")):
        if tcfg[key]:
            if not hasattr(model, part):
                raise ValueError(f"train.{key}: model.arch={mcfg.arch} has no {part}")
            loader(getattr(model, part), tcfg[key])
    if tcfg["init_from"] and resume_path(tcfg, out_dir) is None:
        fresh = init_from_checkpoint(model, sng.repo_path(tcfg["init_from"]),
                                     tokenizer.token_table() if tokenizer is not None else None)
        if main:
            print(f"[train] weights from {tcfg['init_from']}; initialised here: "
                  f"{', '.join(fresh) or 'none'}", flush=True)
    model = model.to(device)
    optimizer = torch.optim.AdamW(model.parameters(), lr=float(tcfg["lr"]),
                                  weight_decay=float(tcfg["weight_decay"]))
    bs = int(tcfg["batch_size"])
    weights = None
    if dcfg["balance"] == "tags":
        weights, shares = balance_weights(train_ds.tags(), float(dcfg["balance_power"]),
                                          tuple(dcfg["balance_first"]))
        if main:
            print("[data] balanced by tag: " + ", ".join(
                f"{c} {n} samples -> {p:.1%} of draws" for c, (n, p) in shares.items()),
                flush=True)
    sampler = EpochBatchSampler(len(train_ds), bs, seed, rank, world, weights)
    workers = int(dcfg["num_workers"])
    train_loader = DataLoader(train_ds, batch_sampler=sampler, num_workers=workers,
                              persistent_workers=workers > 0,
                              collate_fn=getattr(train_ds, "collate", None))
    val_loader = DataLoader(val_ds, batch_size=bs, shuffle=False, num_workers=workers,
                            collate_fn=getattr(val_ds, "collate", None))
    epochs = int(tcfg["epochs"])
    steps_per_epoch = len(sampler)
    max_steps = int(tcfg["max_steps"])
    total = epochs * steps_per_epoch
    if max_steps:
        total = min(total, max_steps)
    schedule = LrSchedule(tcfg["schedule"], total, float(tcfg["warmup_ratio"]),
                          float(tcfg["lr_factor"]), int(tcfg["lr_patience"]),
                          float(tcfg["min_lr_ratio"]))
    scheduler = torch.optim.lr_scheduler.LambdaLR(optimizer, schedule)
    metric, patience = str(tcfg["stop_metric"]), int(tcfg["patience"])
    sign = -1.0 if higher_is_better(metric) else 1.0      # minimise sign * value
    # progress: next epoch to run and batches of it already done
    state = {"step": 0, "epoch": 0, "batch": 0, "best": None, "best_epoch": -1,
             "bad_epochs": 0}
    history: list[dict] = []
    resume = resume_path(tcfg, out_dir)
    if resume is not None:
        ckpt = load_checkpoint(resume)
        if ckpt.get("data_hash", data_hash) != data_hash:
            raise ValueError(f"train.resume {str(resume)!r}: trained on data "
                             f"{ckpt.get('data_hash')}, this run's data is {data_hash}")
        model.load_state_dict(ckpt["model"])
        optimizer.load_state_dict(ckpt["optimizer"])
        scheduler.load_state_dict(ckpt["scheduler"])
        history = ckpt.get("history", [])
        if "progress" in ckpt:
            state.update(ckpt["progress"])
            schedule.load_state_dict(ckpt["lr_schedule"])
            if state["batch"] and ckpt.get("steps_per_epoch") != steps_per_epoch:
                raise ValueError(f"train.resume {str(resume)!r}: stopped inside an epoch of "
                                 f"{ckpt.get('steps_per_epoch')} steps, this run's epochs have "
                                 f"{steps_per_epoch} (batch size, data or processes changed)")
            if main and "rng" in ckpt:
                set_rng_states(ckpt["rng"])
        else:                                    # a checkpoint written before progress existed
            state.update(step=ckpt["step"], epoch=ckpt["epoch"] + 1)
        if main:
            print(f"[train] resumed {resume} at step {state['step']}, epoch {state['epoch'] + 1}"
                  f" batch {state['batch']}/{steps_per_epoch}", flush=True)
    qa = bool(mcfg.qa)
    qa_weights = (float(cfg["qa"]["trajectory_weight"]), float(cfg["qa"]["text_weight"]))
    pose_w = pose_weight_tensor(tcfg)
    net = QaObjective(model) if qa else model
    ddp = DistributedDataParallel(net) if world > 1 else net
    autocast = ((lambda: torch.autocast("cuda", dtype=torch.bfloat16)) if use_cuda
                else nullcontext)
    nav = bool(tcfg["nav_metrics"])
    writer = None
    if main:
        out_dir.mkdir(parents=True, exist_ok=True)
        (out_dir / "config.json").write_text(json.dumps(cfg, indent=2))
        if tokenizer is not None:
            tokenizer.save(out_dir / "tokenizer.json")
        if resume is not None and resume.parent.resolve() == out_dir.resolve():
            _rewrite_logs(out_dir, state["step"], history)
        elif resume is None:                     # a fresh run: no logs or best.pt of an old one
            for name in ("train.csv", "val.csv", "best.pt", "val_expert.json"):
                (out_dir / name).unlink(missing_ok=True)
        # tensorboard's writer imports its whole stack (~1 s): only when a run logs
        from torch.utils.tensorboard import SummaryWriter
        writer = SummaryWriter(str(out_dir / "tensorboard"),
                               purge_step=state["step"] + 1 if resume is not None else None)
        if nav and hasattr(val_ds, "scene") and not (out_dir / "val_expert.json").exists():
            expert = expert_navigation(val_ds)
            (out_dir / "val_expert.json").write_text(json.dumps(expert, indent=1))
            print("[val] expert on the validation split: " + ", ".join(
                f"{k[len('expert_nav_'):]} {v:.0f}" if "_n_" in k or k.endswith("decided")
                else f"{k[len('expert_nav_'):]} {v:.3f}" for k, v in expert.items()),
                flush=True)
        print(f"[train] {len(train_ds)} train samples ({steps_per_epoch} steps/epoch of {bs} x "
              f"{world}), {len(val_ds)} val samples, cap {epochs} epochs, schedule "
              f"{tcfg['schedule']}, stop on {metric} patience {patience or 'off'}", flush=True)
    tok_json = tokenizer.tokenizer.to_str() if tokenizer is not None else None
    token_table = tokenizer.token_table() if tokenizer is not None else None
    last_val: dict[str, float] = ({k: v for k, v in history[-1].items()
                                   if k not in ("epoch", "step")} if history else {})
    ckpt_path, best_path = out_dir / "last.pt", out_dir / "best.pt"
    every = int(tcfg["checkpoint_every"])

    def checkpoint(path: Path) -> None:
        done_epoch = state["epoch"] - 1 if state["batch"] == 0 else state["epoch"]
        save_checkpoint(path, config=cfg, model_config=mcfg.to_dict(),
                        model=model.state_dict(), optimizer=optimizer.state_dict(),
                        scheduler=scheduler.state_dict(), lr_schedule=schedule.state_dict(),
                        progress=dict(state), steps_per_epoch=steps_per_epoch,
                        step=state["step"], epoch=done_epoch, rng=rng_states(),
                        history=history, tokenizer=tok_json, token_table=token_table,
                        data_hash=data_hash, val=last_val)

    stop_reason = ""
    if max_steps and state["step"] >= max_steps:
        stop_reason = "max_steps"
    elif patience and state["bad_epochs"] >= patience:      # resumed after it had stopped
        stop_reason = "plateau"
    while not stop_reason and state["epoch"] < epochs:
        epoch = state["epoch"]
        sampler.set_epoch(epoch, state["batch"])
        ddp.train()
        t0, seen = time.perf_counter(), 0
        progress = main and bool(tcfg["progress"])
        bar = tqdm(total=steps_per_epoch, initial=state["batch"], disable=not progress,
                   desc=f"epoch {epoch + 1}/{epochs}", mininterval=5.0)
        batches = iter(train_loader) if state["batch"] < steps_per_epoch else iter(())
        for batch in batches:
            torch.manual_seed(step_seed(seed, rank, state["step"]))
            parts: dict[str, float] = {}
            if qa:
                with autocast():
                    loss, parts = qa_step_loss(ddp, batch, device, model.cfg, qa_weights,
                                               pose_w)
                n_batch = int(parts.pop("n_pred"))
            else:
                with autocast():
                    pred = ddp(**model_inputs(batch, device, model.cfg))
                loss = l1_loss(pred, batch["future"].to(device), pose_w)
                n_batch = len(pred)
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            if tcfg["grad_clip"]:
                torch.nn.utils.clip_grad_norm_(model.parameters(), float(tcfg["grad_clip"]))
            optimizer.step()
            scheduler.step()
            state["step"] += 1
            state["batch"] += 1
            seen += n_batch * world
            bar.update(1)
            step = state["step"]
            if main and (step % int(tcfg["log_every"]) == 0 or step == 1):
                rate = seen / max(time.perf_counter() - t0, 1e-9)
                row = {"step": step, "epoch": epoch + 1, "lr": scheduler.get_last_lr()[0],
                       "loss": loss.item(), "samples_per_s": rate, **parts}
                _append_csv(out_dir / "train.csv", row)
                writer.add_scalar("train/loss", row["loss"], step)
                writer.add_scalar("train/lr", row["lr"], step)
                writer.add_scalar("train/samples_per_s", rate, step)
                for k, v in parts.items():
                    writer.add_scalar(f"train/{k}", v, step)
                bar.set_postfix(loss=f"{row['loss']:.3f}", sps=f"{rate:.0f}")
                if not progress:
                    print(f"[train] epoch {epoch + 1} batch {state['batch']}/{steps_per_epoch} "
                          f"step {step} loss {row['loss']:.4f} lr {row['lr']:.2e} "
                          f"{rate:.1f} samples/s" + "".join(
                              f" {k} {v:.4f}" for k, v in parts.items()), flush=True)
            if max_steps and step >= max_steps:
                stop_reason = "max_steps"
            elif stop.requested:
                stop_reason = "signal"
            elif main and every and step % every == 0 and state["batch"] < steps_per_epoch:
                checkpoint(ckpt_path)
            if stop_reason:
                break
        bar.close()
        epoch_rate = seen / max(time.perf_counter() - t0, 1e-9)
        complete = state["batch"] >= steps_per_epoch
        if main and (complete or stop_reason == "max_steps"):
            last_val = evaluate(model, val_loader, device, autocast, nav)
            last_val["train_samples_per_s"] = epoch_rate
            last_val["lr"] = scheduler.get_last_lr()[0]
            row = {"epoch": epoch + 1, "step": state["step"], **last_val}
            history.append(row)
            _append_csv(out_dir / "val.csv", row)
            for k, v in last_val.items():
                writer.add_scalar(f"val/{k}", v, state["step"])
            print(_val_line(epoch + 1, state["step"], last_val, epoch_rate, last_val["lr"]),
                  flush=True)
        if complete:
            improved = False
            if main:
                value = float(last_val[metric]) if metric in last_val else float("nan")
                best = state["best"]
                improved = math.isfinite(value) and (
                    best is None or sign * value < sign * best - float(tcfg["min_delta"]))
                if improved:
                    state.update(best=value, best_epoch=epoch, bad_epochs=0)
                else:
                    state["bad_epochs"] += 1
            if world > 1:            # rank 0 decides; every rank applies the same schedule
                flag = torch.tensor([int(improved), state["bad_epochs"]], device=device)
                dist.broadcast(flag, 0)
                improved, state["bad_epochs"] = bool(flag[0]), int(flag[1])
            if schedule.epoch_end(improved) and main:
                print(f"[train] {metric} flat for {int(tcfg['lr_patience'])} epochs: lr x "
                      f"{float(tcfg['lr_factor'])} -> {float(tcfg['lr']) * schedule.scale:.2e}",
                      flush=True)
            state["epoch"], state["batch"] = epoch + 1, 0
            if patience and state["bad_epochs"] >= patience:
                stop_reason = "plateau"
            if main and improved:
                checkpoint(best_path)
        if main:
            checkpoint(ckpt_path)
            plot_curves(out_dir)
        if world > 1:
            dist.barrier()
    stop_reason = stop_reason or "max_epochs"
    if main:
        best_txt = (f"best {metric} {state['best']:.4f} at epoch {state['best_epoch'] + 1}"
                    if state["best"] is not None else "no complete epoch validated")
        print(f"[train] stopped ({stop_reason}) at step {state['step']}; {best_txt}", flush=True)
    if writer is not None:
        writer.close()
    if world > 1:
        dist.destroy_process_group()
    return {"checkpoint": str(ckpt_path), "best": str(best_path) if best_path.exists() else "",
            "val": last_val, "stop_reason": stop_reason, "step": state["step"],
            "best_metric": state["best"], "best_epoch": state["best_epoch"] + 1}
