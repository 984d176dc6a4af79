"""The training loop: AdamW + warm-up/cosine, bf16 autocast on GPU, DistributedDataParallel
under torchrun (gloo on CPU, nccl on GPU), checkpoints that carry their config, resume,
TensorBoard + CSV + loss-curve PNG, validation every epoch (L2 and route following)."""

from __future__ import annotations

import csv
import json
import math
import os
import random
import time
from contextlib import nullcontext
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.distributed as dist
from torch.nn.parallel import DistributedDataParallel
from torch.utils.data import DataLoader, Dataset
from torch.utils.data.distributed import DistributedSampler
from tqdm import tqdm

import sng
from sng.models import INPUT_NAMES, ModelConfig, build_model
from sng.training import metrics
from sng.training.config import model_config
from sng.models.pretrained import load_qwen2, load_siglip
from sng.models.hf_tokenizer import TOKENIZER_FILE, HfTbtTokenizer
from sng.models.tokenizer import TbtTokenizer
from sng.training.synthetic import SYNTHETIC_CORPUS, SyntheticDataset

CHECKPOINT_FORMAT = "sng-checkpoint-1"


def run_dir(out_dir: str | Path) -> Path:
    """A relative train.out_dir is relative to the repository root (its runs/ is git-ignored)."""
    return sng.repo_path(out_dir)


def seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed % (1 << 32))
    torch.manual_seed(seed)


def tokenizer_dir(cfg: dict) -> str:
    """``train.tokenizer_dir``, or ``train.init_qwen2`` when that folder holds a tokenizer.json
    (pretrained decoder weights need their own tokenizer's ids), or "" (project tokenizer)."""
    tcfg = cfg["train"]
    if tcfg.get("tokenizer_dir"):
        return str(sng.repo_path(tcfg["tokenizer_dir"]))
    if tcfg.get("init_qwen2") and (sng.repo_path(tcfg["init_qwen2"]) / TOKENIZER_FILE).is_file():
        return str(sng.repo_path(tcfg["init_qwen2"]))
    return ""


def tbt_tokenizer(cfg: dict, mcfg: ModelConfig, corpus: list[str]) -> Any:
    """The training tokenizer: the local HF folder of ``tokenizer_dir(cfg)``, else one trained
    with ``tokenizers`` on ``corpus``. Both have ``encode``, ``token_table``, ``save``."""
    folder = tokenizer_dir(cfg)
    if folder:
        return HfTbtTokenizer.load(folder, mcfg.decoder.max_text_tokens)
    return TbtTokenizer.train(corpus, mcfg.decoder.max_text_tokens)


def build_datasets(cfg: dict, mcfg: ModelConfig) -> tuple[Dataset, Dataset, Any, str]:
    """(train, val, tokenizer or None, data hash) for ``cfg["data"]["kind"]``."""
    data = cfg["data"]
    if data["kind"] == "synthetic":
        seed = cfg["train"]["seed"]
        tokenizer = tbt_tokenizer(cfg, mcfg, list(SYNTHETIC_CORPUS))
        return (SyntheticDataset(mcfg, data["synthetic_train"], seed),
                SyntheticDataset(mcfg, data["synthetic_val"], seed + 1_000_003), tokenizer,
                f"synthetic:{data['synthetic_train']}:{data['synthetic_val']}:{seed}")
    if data["kind"] == "sng":
        from sng.training import world_data
        return world_data.build(cfg, mcfg)
    raise ValueError(f"data.kind: {data['kind']!r} is not one of sng, synthetic")


def lr_factor(step: int, total: int, warmup_ratio: float) -> float:
    """Linear warm-up over warmup_ratio * total steps, then cosine from 1 to 0."""
    warm = max(1, int(round(warmup_ratio * total)))
    if step < warm:
        return (step + 1) / warm
    progress = min(1.0, (step - warm) / max(1, total - warm))
    return 0.5 * (1.0 + math.cos(math.pi * progress))


def model_inputs(batch: dict[str, torch.Tensor], device: torch.device) -> dict[str, torch.Tensor]:
    return {k: batch[k].to(device, non_blocking=True) for k in INPUT_NAMES}


def l1_loss(pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    return (pred.float() - target.float()).abs().mean()


@torch.no_grad()
def evaluate(model: torch.nn.Module, loader: DataLoader, device: torch.device,
             autocast: Any) -> dict[str, float]:
    model.eval()
    sums: dict[str, float] = {}
    count, loss_sum = 0, 0.0
    for batch in loader:
        with autocast():
            pred = model(**model_inputs(batch, device)).float()
        target = batch["future"].to(device)
        loss_sum += l1_loss(pred, target).item() * len(target)
        cpu_batch = {k: v for k, v in batch.items() if k in ("future", "route_ego", "junction")}
        for k, v in metrics.summarize(pred.cpu(), cpu_batch).items():
            sums[k] = sums.get(k, 0.0) + float(v.sum())
        count += len(target)
    out = metrics.finalize(sums, count)
    out["l1"] = loss_sum / max(count, 1)
    model.train()
    return out


def save_checkpoint(path: Path, **payload: Any) -> None:
    tmp = path.with_suffix(".tmp")
    torch.save({"format": CHECKPOINT_FORMAT, **payload}, tmp)
    os.replace(tmp, path)


def load_checkpoint(path: str | Path) -> dict:
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"checkpoint {str(path)!r}: does not exist")
    ckpt = torch.load(path, map_location="cpu", weights_only=False)
    if not isinstance(ckpt, dict) or ckpt.get("format") != CHECKPOINT_FORMAT:
        raise ValueError(f"checkpoint {str(path)!r}: not a {CHECKPOINT_FORMAT} file")
    return ckpt


def plot_curves(out_dir: Path) -> None:
    """loss_curve.png from train.csv and val.csv."""
    import matplotlib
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
    new = not path.exists()
    with path.open("a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(row))
        if new:
            w.writeheader()
        w.writerow(row)


def train(cfg: dict) -> dict:
    """Run training as configured; returns {"checkpoint": path, "val": last metrics}."""
    world = int(os.environ.get("WORLD_SIZE", "1"))
    rank = int(os.environ.get("RANK", "0"))
    local_rank = int(os.environ.get("LOCAL_RANK", "0"))
    use_cuda = torch.cuda.is_available()
    if world > 1:
        dist.init_process_group(backend="nccl" if use_cuda else "gloo")
    device = torch.device(f"cuda:{local_rank}" if use_cuda else "cpu")
    if use_cuda:
        torch.cuda.set_device(device)
    tcfg = cfg["train"]
    if tcfg["threads"]:
        torch.set_num_threads(int(tcfg["threads"]))
    seed_everything(int(tcfg["seed"]) + rank)
    out_dir = run_dir(tcfg["out_dir"])
    main = rank == 0
    mcfg = model_config(cfg)
    train_ds, val_ds, tokenizer, data_hash = build_datasets(cfg, mcfg)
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
    model = model.to(device)
    optimizer = torch.optim.AdamW(model.parameters(), lr=float(tcfg["lr"]),
                                  weight_decay=float(tcfg["weight_decay"]))
    bs = int(tcfg["batch_size"])
    sampler = DistributedSampler(train_ds, num_replicas=world, rank=rank, shuffle=True,
                                 seed=int(tcfg["seed"]), drop_last=True) if world > 1 else None
    generator = torch.Generator().manual_seed(int(tcfg["seed"]))
    workers = int(cfg["data"]["num_workers"])
    train_loader = DataLoader(train_ds, batch_size=bs, shuffle=sampler is None, sampler=sampler,
                              drop_last=len(train_ds) >= bs, num_workers=workers,
                              generator=generator, persistent_workers=workers > 0)
    val_loader = DataLoader(val_ds, batch_size=bs, shuffle=False, num_workers=workers)
    epochs = int(tcfg["epochs"])
    total = epochs * len(train_loader)
    if tcfg["max_steps"]:
        total = min(total, int(tcfg["max_steps"]))
    scheduler = torch.optim.lr_scheduler.LambdaLR(
        optimizer, lambda s: lr_factor(s, total, float(tcfg["warmup_ratio"])))
    step, start_epoch, history = 0, 0, []
    if tcfg["resume"]:
        ckpt = load_checkpoint(tcfg["resume"])
        model.load_state_dict(ckpt["model"])
        optimizer.load_state_dict(ckpt["optimizer"])
        scheduler.load_state_dict(ckpt["scheduler"])
        step, start_epoch, history = ckpt["step"], ckpt["epoch"] + 1, ckpt.get("history", [])
    ddp = DistributedDataParallel(model) if world > 1 else model
    autocast = ((lambda: torch.autocast("cuda", dtype=torch.bfloat16)) if use_cuda
                else nullcontext)
    writer = None
    if main:
        out_dir.mkdir(parents=True, exist_ok=True)
        (out_dir / "config.json").write_text(json.dumps(cfg, indent=2))
        if tokenizer is not None:
            tokenizer.save(out_dir / "tokenizer.json")
        from torch.utils.tensorboard import SummaryWriter
        writer = SummaryWriter(str(out_dir / "tensorboard"))
    tok_json = tokenizer.tokenizer.to_str() if tokenizer is not None else None
    token_table = tokenizer.token_table() if tokenizer is not None else None
    last_val: dict[str, float] = {}
    ckpt_path = out_dir / "last.pt"
    done = bool(tcfg["max_steps"]) and step >= int(tcfg["max_steps"])
    for epoch in range(start_epoch, epochs):
        if done:
            break
        if sampler is not None:
            sampler.set_epoch(epoch)
        ddp.train()
        bar = tqdm(train_loader, desc=f"epoch {epoch + 1}/{epochs}", disable=not (
            main and tcfg["progress"]), mininterval=5.0)
        t0, seen = time.perf_counter(), 0
        for batch in bar:
            with autocast():
                pred = ddp(**model_inputs(batch, device))
            loss = l1_loss(pred, batch["future"].to(device))
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            if tcfg["grad_clip"]:
                torch.nn.utils.clip_grad_norm_(model.parameters(), float(tcfg["grad_clip"]))
            optimizer.step()
            scheduler.step()
            step += 1
            seen += len(pred) * world
            if main and (step % int(tcfg["log_every"]) == 0 or step == 1):
                rate = seen / max(time.perf_counter() - t0, 1e-9)
                row = {"step": step, "epoch": epoch + 1, "lr": scheduler.get_last_lr()[0],
                       "loss": loss.item(), "samples_per_s": rate}
                _append_csv(out_dir / "train.csv", row)
                writer.add_scalar("train/loss", row["loss"], step)
                writer.add_scalar("train/lr", row["lr"], step)
                writer.add_scalar("train/samples_per_s", rate, step)
                bar.set_postfix(loss=f"{row['loss']:.3f}", sps=f"{rate:.0f}")
            if tcfg["max_steps"] and step >= int(tcfg["max_steps"]):
                done = True
                break
        epoch_rate = seen / max(time.perf_counter() - t0, 1e-9)
        if main:
            last_val = evaluate(model, val_loader, device, autocast)
            last_val["train_samples_per_s"] = epoch_rate
            row = {"epoch": epoch + 1, "step": step, **last_val}
            _append_csv(out_dir / "val.csv", row)
            for k, v in last_val.items():
                writer.add_scalar(f"val/{k}", v, step)
            history.append(row)
            print(f"[val] epoch {epoch + 1} step {step} l1 {last_val['l1']:.3f} "
                  f"l2 {last_val['l2_mean']:.3f} m wrong-branch {last_val['wrong_branch_rate']:.3f}"
                  f" ({epoch_rate:.1f} samples/s)", flush=True)
            save_checkpoint(ckpt_path, config=cfg, model_config=mcfg.to_dict(),
                            model=model.state_dict(), optimizer=optimizer.state_dict(),
                            scheduler=scheduler.state_dict(), step=step, epoch=epoch,
                            history=history, tokenizer=tok_json, token_table=token_table,
                            data_hash=data_hash,
                            val=last_val)
            plot_curves(out_dir)
        if world > 1:
            dist.barrier()
    if writer is not None:
        writer.close()
    if world > 1:
        dist.destroy_process_group()
    return {"checkpoint": str(ckpt_path), "val": last_val}
