"""Training loop, resume, export and DDP on small synthetic data (seconds each)."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from sng.models import INPUT_NAMES, ModelConfig
from sng.models.tokenizer import TableEncoder
from sng.training.config import load_config
from sng.training.export import example_inputs, export, read_extra_files
from sng.training.trainer import lr_factor, load_checkpoint, train

PYTHON_DIR = Path(__file__).resolve().parents[1] / "python"
SMALL = ["data.kind=synthetic", "data.num_workers=0", "data.synthetic_train=64",
         "data.synthetic_val=16", "train.batch_size=16", "train.progress=false",
         "train.log_every=1", "model.vision.num_layers=1", "model.decoder.num_layers=1",
         "train.threads=1"]


def _cfg(tmp_path: Path, *extra: str) -> dict:
    return load_config(None, [*SMALL, f"train.out_dir={tmp_path}", *extra])


def test_lr_schedule_warms_up_then_decays_to_zero() -> None:
    total = 100
    values = [lr_factor(s, total, 0.03) for s in range(total)]
    assert values[0] == pytest.approx(1 / 3) and values[2] == pytest.approx(1.0)
    assert all(a >= b for a, b in zip(values[3:], values[4:]))
    assert values[-1] < 0.01


def test_training_lowers_the_loss_and_writes_its_logs(tmp_path: Path) -> None:
    result = train(_cfg(tmp_path, "train.epochs=3", "train.lr=1e-3", "model.arch=transfuser"))
    rows = list(csv.DictReader((tmp_path / "train.csv").open()))
    val = list(csv.DictReader((tmp_path / "val.csv").open()))
    assert len(val) == 3
    assert float(rows[-1]["loss"]) < float(rows[0]["loss"])
    for name in ("loss_curve.png", "config.json", "tokenizer.json", "last.pt"):
        assert (tmp_path / name).stat().st_size > 0
    assert list((tmp_path / "tensorboard").iterdir())
    ckpt = load_checkpoint(result["checkpoint"])
    assert ckpt["config"]["model"]["arch"] == "transfuser" and ckpt["epoch"] == 2
    assert set(result["val"]) >= {"l2_mean", "wrong_branch_rate", "l1"}


def test_resume_continues_from_the_checkpoint(tmp_path: Path) -> None:
    train(_cfg(tmp_path, "train.epochs=1"))
    first = load_checkpoint(tmp_path / "last.pt")
    out2 = tmp_path / "resumed"
    train(_cfg(out2, "train.epochs=2", f"train.resume={tmp_path / 'last.pt'}"))
    second = load_checkpoint(out2 / "last.pt")
    assert second["step"] == 2 * first["step"] and second["epoch"] == 1
    assert len(second["history"]) == 2


@pytest.mark.parametrize("bad,message", [
    (["train.epochs"], "expected key.sub=value"), (["optim.lr=1"], "unknown section"),
    (["train.lr_max=1"], "unknown key"), (["model.navigation=gps"], "ModelConfig.navigation"),
    (["data.kind=lidar"], "data.kind")])
def test_bad_config_is_named(tmp_path: Path, bad: list, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        cfg = _cfg(tmp_path, *bad)
        train(cfg)


def test_export_round_trip_metadata_and_parity(tmp_path: Path) -> None:
    train(_cfg(tmp_path, "train.max_steps=2"))
    out = tmp_path / "models" / "m.pt"
    meta = export(tmp_path / "last.pt", out, name="m")
    assert meta["parity_max_abs_diff"] <= 1e-5
    stored, table = read_extra_files(out)
    assert stored["name"] == "m" and stored["format_version"] == 1
    assert stored["image_preprocessing"]["channel_order"] == "RGB"
    assert stored["path"] == {"num_points": 4, "spacing_m": 10.0,
                              "noise": "off at inference (SngParams defaults)"}
    assert [i["name"] for i in stored["input_spec"]["inputs"]] == list(INPUT_NAMES)
    assert stored["training_data_hash"].startswith("synthetic:")
    assert json.loads(out.with_suffix(".json").read_text())["name"] == "m"
    ids, mask = TableEncoder(table).encode("In 35 m (4 s), turn left.")
    assert len(ids) == table["max_tokens"] and ids[0] == table["bos"] and sum(mask) == 13
    # the file runs on another batch size, as the runtime will call it
    loaded = torch.jit.load(str(out))
    x = example_inputs(ModelConfig.from_dict(stored["config"]), 5, seed=3)
    assert loaded(*(x[k] for k in INPUT_NAMES)).shape == (5, 8, 3)


def test_export_cli_applies_a_command_override(tmp_path: Path) -> None:
    train(_cfg(tmp_path, "train.max_steps=1", "model.arch=ego_mlp", "model.navigation=command"))
    out = tmp_path / "fixed.pt"
    proc = subprocess.run([sys.executable, "export.py", "--checkpoint", str(tmp_path / "last.pt"),
                           "--out", str(out), "--set", "command_override=left"],
                          cwd=PYTHON_DIR, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "parity max abs diff" in proc.stdout
    meta, _ = read_extra_files(out)
    assert meta["command_override"] == "left"


def test_ddp_two_processes_with_gloo(tmp_path: Path) -> None:
    env = dict(os.environ, OMP_NUM_THREADS="1")
    cmd = [sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node=2",
           "train.py", *SMALL, "train.max_steps=3", "train.epochs=1", "model.arch=ego_mlp",
           "model.navigation=command", f"train.out_dir={tmp_path}"]
    proc = subprocess.run(cmd, cwd=PYTHON_DIR, env=env, capture_output=True, text=True,
                          timeout=240)
    assert proc.returncode == 0, proc.stderr[-3000:]
    ckpt = load_checkpoint(tmp_path / "last.pt")
    assert ckpt["step"] == 2  # 64 samples / (2 ranks x 16) = 2 steps per epoch
    assert "[val] epoch 1" in proc.stdout


@pytest.mark.parametrize("path", sorted((PYTHON_DIR / "configs").glob("*.yaml")),
                         ids=lambda p: p.name)
def test_shipped_configs_load(path: Path) -> None:
    cfg = load_config(path)
    assert cfg["model"]["name"] == path.stem
    assert cfg["train"]["out_dir"] == f"runs/{path.stem}"
