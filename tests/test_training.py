"""Training loop, resume, export and DDP on small synthetic data (seconds each)."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from sng.models import INPUT_NAMES, ModelConfig
from sng.models.tokenizer import TableEncoder
from sng.training.config import load_config
from sng.training.export import example_inputs, export, read_extra_files
from sng.training.trainer import l1_loss, load_checkpoint, lr_factor, pose_weight_tensor, train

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


# ---- schedule, sampler, balance ------------------------------------------------------------

def test_plateau_schedule_reduces_after_patience_down_to_its_floor() -> None:
    from sng.training.trainer import LrSchedule
    s = LrSchedule("plateau", total=100, warmup_ratio=0.1, factor=0.5, patience=2, min_ratio=0.2)
    assert s(0) == pytest.approx(0.1) and s(9) == 1.0 and s(50) == 1.0
    assert [s.epoch_end(improved) for improved in (False, True, False, False)] == [
        False, False, False, True]
    assert s(50) == 0.5
    for _ in range(6):
        s.epoch_end(False)
    assert s(50) == 0.2                                # floor
    t = LrSchedule("plateau", 100, 0.1)
    t.load_state_dict(s.state_dict())
    assert t(50) == 0.2 and t.bad_epochs == s.bad_epochs
    cos = LrSchedule("cosine", 100, 0.03)
    assert cos(50) == lr_factor(50, 100, 0.03) and not cos.epoch_end(False)


def test_sampler_order_is_a_function_of_seed_and_epoch_and_resumes_mid_epoch() -> None:
    from sng.training.sampler import EpochBatchSampler
    s = EpochBatchSampler(10, 3, seed=5)
    assert len(s) == 3                                 # the partial 4th batch is dropped
    s.set_epoch(0)
    e0 = list(s)
    assert [len(b) for b in e0] == [3, 3, 3] and all(e == 0 for b in e0 for _, e in b)
    positions = [i for b in e0 for i, _ in b]
    assert len(set(positions)) == 9 and set(positions) <= set(range(10))
    s.set_epoch(0)
    assert list(s) == e0
    s.set_epoch(1)
    assert [i for b in s for i, _ in b] != positions
    s.set_epoch(0, start_batch=2)
    assert list(s) == e0[2:]
    ranks = [EpochBatchSampler(10, 2, seed=5, rank=r, world=2) for r in (0, 1)]
    for r in ranks:
        r.set_epoch(0)
    got = [[i for b in r for i, _ in b] for r in ranks]
    assert len(got[0]) == len(got[1]) == 4 and not set(got[0]) & set(got[1])
    assert len(EpochBatchSampler(2, 4, seed=0)) == 1   # fewer samples than a batch: one batch
    with pytest.raises(ValueError, match="weights"):
        EpochBatchSampler(3, 1, 0, weights=np.array([1.0, -1.0, 1.0]))


def test_balanced_sampling_draws_each_maneuver_class_equally() -> None:
    from sng.training.sampler import EpochBatchSampler, balance_weights, maneuver_class
    tags = [["straight"]] * 90 + [["turn", "traffic_light"]] * 9 + [[]]
    assert maneuver_class(["traffic_light", "turn"]) == "turn"
    assert maneuver_class([]) == "none" and maneuver_class(["zz_new", "aa_new"]) == "aa_new"
    w, share = balance_weights(tags, power=1.0)
    assert share == {"none": (1, pytest.approx(1 / 3)), "straight": (90, pytest.approx(1 / 3)),
                     "turn": (9, pytest.approx(1 / 3))}
    s = EpochBatchSampler(len(tags), 10, seed=1, weights=w)
    drawn = []
    for epoch in range(30):
        s.set_epoch(epoch)
        drawn += [i for b in s for i, _ in b]
    turn_share = np.mean([90 <= i < 99 for i in drawn])
    assert 0.28 < turn_share < 0.39                    # 1/3 expected, 3000 draws
    _, sqrt_share = balance_weights(tags, power=0.5)
    assert sqrt_share["straight"][1] == pytest.approx(np.sqrt(90) / (np.sqrt(90) + 3 + 1))
    with pytest.raises(ValueError, match="balance_power"):
        balance_weights(tags, power=2.0)
    # data.balance_first ranks a tag before the default order
    assert maneuver_class(["traffic_light", "turn"], ("traffic_light",)) == "traffic_light"
    _, first = balance_weights(tags, power=1.0, first=("traffic_light",))
    assert set(first) == {"none", "straight", "traffic_light"}
    with pytest.raises(ValueError, match="balance_first"):
        balance_weights(tags, first=("red",))


@pytest.mark.parametrize("bad,message", [
    (["data.balance=maneuver"], "data.balance"), (["train.schedule=step"], "train.schedule"),
    (["train.stop_metric=accuracy"], "train.stop_metric"), (["train.lr_factor=1.5"], "lr_factor"),
    (["train.stop_metric=nav_success_rate", "train.nav_metrics=false"], "nav_metrics"),
    (["data.val_filter=highway"], "data.val_filter"), (["data.cameras=[rear]"], "data.cameras"),
    (["train.pose_weights=[1, 2]"], "pose_weights"),
    (["train.pose_weights=[0, 0, 0, 0, 0, 0, 0, 0]"], "pose_weights"),
    (["train.pose_weights=[1, 1, 1, 1, 1, 1, 1, .nan]"], "pose_weights")])
def test_bad_training_options_are_named(tmp_path: Path, bad: list, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        _cfg(tmp_path, *bad)


def test_pose_weights_weigh_each_poses_error_and_keep_the_loss_magnitude(tmp_path: Path) -> None:
    target = torch.zeros(2, 8, 3)
    early = target.clone()
    early[:, 0, 0] = 1.0                          # 1 m off at 0.5 s only
    late = target.clone()
    late[:, 7, 0] = 1.0                           # 1 m off at 4 s only
    inv_t = pose_weight_tensor(_cfg(tmp_path, "train.pose_weights=[8, 4, 2.67, 2, 1.6, 1.33, "
                                              "1.14, 1]")["train"])
    assert pose_weight_tensor(_cfg(tmp_path)["train"]) is None
    assert l1_loss(early, target) == pytest.approx(l1_loss(late, target).item())
    ratio = (l1_loss(early, target, inv_t) / l1_loss(late, target, inv_t)).item()
    assert ratio == pytest.approx(8.0, rel=1e-6)
    uniform = torch.full((8,), 3.0)               # any equal weights: the unweighted loss
    assert l1_loss(early, target, uniform).item() == pytest.approx(l1_loss(early, target).item())


def test_training_uses_the_pose_weights(tmp_path: Path) -> None:
    first_loss = []                               # same seed, same first batch, same init
    for name, w in (("equal", "[]"), ("first", "[1, 0, 0, 0, 0, 0, 0, 0]"),
                    ("last", "[0, 0, 0, 0, 0, 0, 0, 1]")):
        train(_cfg(tmp_path / name, "train.max_steps=1", f"train.pose_weights={w}"))
        rows = list(csv.DictReader((tmp_path / name / "train.csv").open()))
        first_loss.append(float(rows[0]["loss"]))
    equal, first, last = first_loss
    assert first != pytest.approx(equal) and last != pytest.approx(equal)
    assert first < last                           # an untrained plan errs most at 4 s


# ---- plateau, early stopping, best.pt ---------------------------------------------------------

def test_training_stops_at_a_validation_plateau_and_keeps_the_best(tmp_path: Path) -> None:
    # min_delta so large that only the first epoch counts as an improvement
    result = train(_cfg(tmp_path, "train.epochs=10", "train.patience=2", "train.min_delta=1e9",
                        "train.schedule=plateau", "train.lr_patience=1", "train.lr_factor=0.5",
                        "train.warmup_ratio=0.0", "model.arch=ego_mlp",
                        "model.navigation=command"))
    assert result["stop_reason"] == "plateau" and result["best_epoch"] == 1
    val = list(csv.DictReader((tmp_path / "val.csv").open()))
    assert [int(r["epoch"]) for r in val] == [1, 2, 3]
    # plateau LR: full LR in epochs 1-2, halved after epoch 2 (1 epoch without improvement)
    assert [float(r["lr"]) for r in val] == pytest.approx([3e-4, 3e-4, 1.5e-4])
    best, last = load_checkpoint(tmp_path / "best.pt"), load_checkpoint(tmp_path / "last.pt")
    assert best["epoch"] == 0 and last["epoch"] == 2
    assert best["val"]["l2_mean"] == pytest.approx(result["best_metric"])
    # resuming a run that stopped at its plateau does not train on
    again = train(_cfg(tmp_path, "train.epochs=10", "train.patience=2", "train.min_delta=1e9",
                       "train.schedule=plateau", "train.lr_patience=1", "model.arch=ego_mlp",
                       "model.navigation=command", "train.resume=auto"))
    assert again["stop_reason"] == "plateau" and again["step"] == result["step"]
    # a fresh run in the same folder starts new logs and a new best.pt
    train(_cfg(tmp_path, "train.max_steps=1", "model.arch=ego_mlp", "model.navigation=command"))
    assert len(list(csv.DictReader((tmp_path / "val.csv").open()))) == 1
    assert not (tmp_path / "best.pt").exists()


def test_validation_logs_navigation_metrics_on_world_data(tmp_path: Path) -> None:
    from training_data import write_dataset
    data = write_dataset(tmp_path / "data", per_scene=4)
    train(load_config(None, [
        f"data.root={data}", "data.num_workers=0", "train.epochs=1", "train.batch_size=4",
        "train.progress=false", f"train.out_dir={tmp_path / 'run'}", "model.decoder.num_layers=1",
        "model.vision.num_layers=1", "train.threads=1", "data.val_filter=junction"]))
    val = list(csv.DictReader((tmp_path / "run" / "val.csv").open()))
    assert len(val) == 1 and float(val[0]["samples"]) == 4
    for key in ("nav_route_adherence", "nav_wrong_branch_rate", "nav_branches_decided",
                "nav_success_rate", "nav_success_turn_left", "nav_n_turn_left", "l2_mean",
                "left_route", "wrong_branch_rate"):
        assert key in val[0], key
    assert float(val[0]["nav_n_turn_left"]) == 4
    expert = json.loads((tmp_path / "run" / "val_expert.json").read_text())
    assert expert["expert_nav_route_adherence"] == 1.0
    assert expert["expert_nav_wrong_branch_rate"] == 0.0


# ---- resume after a kill ---------------------------------------------------------------------

RESUME = ["data.num_workers=0", "train.epochs=3", "train.batch_size=4", "train.progress=false",
          "model.decoder.num_layers=1", "model.vision.num_layers=1", "train.threads=1",
          "train.checkpoint_every=1", "data.path_noise=true", "train.log_every=1"]


@pytest.fixture(scope="module")
def resume_setup(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    """A world dataset and the uninterrupted run on it (3 epochs x 4 steps, path noise on)."""
    from training_data import write_dataset
    root = tmp_path_factory.mktemp("resume")
    data = write_dataset(root / "data")
    full = root / "full"
    train(load_config(None, [f"data.root={data}", f"train.out_dir={full}", *RESUME]))
    return data, load_checkpoint(full / "last.pt")


def _assert_same_run(got: dict, want: dict) -> None:
    assert got["step"] == want["step"] == 12
    for k, v in want["model"].items():
        assert torch.equal(got["model"][k], v), k
    for k, v in want["optimizer"]["state"].items():
        for name, t in v.items():
            assert torch.equal(got["optimizer"]["state"][k][name], t), (k, name)
    assert [r["l2_mean"] for r in got["history"]] == [r["l2_mean"] for r in want["history"]]


class _Killed(Exception):
    pass


@pytest.mark.parametrize("saves_before_kill", [4, 7])
def test_a_run_killed_after_any_checkpoint_resumes_to_identical_weights(
        resume_setup: tuple, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        saves_before_kill: int) -> None:
    # saves: step 1, 2, 3, best.pt + last.pt at the end of epoch 1, step 5, ...: 4 dies between
    # writing best.pt and last.pt (the epoch's validation is lost and redone), 7 inside epoch 2
    from sng.training import trainer
    data, want = resume_setup
    real, calls = trainer.save_checkpoint, []

    def dying(path: Path, **payload: object) -> None:
        real(path, **payload)
        calls.append(path.name)
        if len(calls) == saves_before_kill:
            raise _Killed
    monkeypatch.setattr(trainer, "save_checkpoint", dying)
    cfg = load_config(None, [f"data.root={data}", f"train.out_dir={tmp_path}", *RESUME])
    with pytest.raises(_Killed):
        train(cfg)
    monkeypatch.undo()
    result = train(load_config(None, [f"data.root={data}", f"train.out_dir={tmp_path}",
                                      *RESUME, "train.resume=auto"]))
    assert result["stop_reason"] == "max_epochs"
    _assert_same_run(load_checkpoint(tmp_path / "last.pt"), want)
    steps = [int(r["step"]) for r in csv.DictReader((tmp_path / "train.csv").open())]
    assert steps == list(range(1, 13))                 # no step logged twice
    assert [int(r["epoch"]) for r in csv.DictReader((tmp_path / "val.csv").open())] == [1, 2, 3]


def test_sigterm_stops_with_a_checkpoint_and_the_run_resumes_identically(
        resume_setup: tuple, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import signal as signal_mod

    from sng.training import trainer
    data, want = resume_setup
    real, calls = trainer.l1_loss, []

    def loss_then_term(pred: torch.Tensor, target: torch.Tensor, *weights) -> torch.Tensor:
        calls.append(pred.requires_grad)               # training steps, not validation
        if sum(calls) == 6 and pred.requires_grad:     # during step 6 (epoch 2)
            os.kill(os.getpid(), signal_mod.SIGTERM)
        return real(pred, target, *weights)
    monkeypatch.setattr(trainer, "l1_loss", loss_then_term)
    args = [f"data.root={data}", f"train.out_dir={tmp_path}", *RESUME,
            "train.checkpoint_every=0"]
    result = train(load_config(None, args))
    assert result["stop_reason"] == "signal" and result["step"] == 6
    assert load_checkpoint(tmp_path / "last.pt")["progress"]["batch"] == 2
    monkeypatch.undo()
    train(load_config(None, [*args, "train.resume=auto"]))
    _assert_same_run(load_checkpoint(tmp_path / "last.pt"), want)


def test_sigkill_at_a_random_moment_with_a_worker_process_then_resume(
        resume_setup: tuple, tmp_path: Path) -> None:
    import signal as signal_mod
    import time
    data, want = resume_setup
    args = [sys.executable, "train.py", f"data.root={data}", f"train.out_dir={tmp_path}",
            *RESUME, "data.num_workers=1"]
    env = dict(os.environ, OMP_NUM_THREADS="1")
    proc = subprocess.Popen(args, cwd=PYTHON_DIR, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, start_new_session=True)
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and proc.poll() is None:
        if (tmp_path / "last.pt").exists() and load_checkpoint(tmp_path / "last.pt")["step"] >= 5:
            break
        time.sleep(0.05)
    assert proc.poll() is None, proc.stderr.read().decode()[-2000:]
    os.killpg(proc.pid, signal_mod.SIGKILL)            # the trainer and its worker
    proc.wait()
    killed_at = load_checkpoint(tmp_path / "last.pt")["step"]
    assert 5 <= killed_at < 12
    done = subprocess.run([*args, "--resume", "auto"], check=False, cwd=PYTHON_DIR, env=env,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert f"resumed {tmp_path / 'last.pt'} at step {killed_at}" in done.stdout
    _assert_same_run(load_checkpoint(tmp_path / "last.pt"), want)


def test_a_two_camera_model_trains_and_exports_with_its_extra_input(tmp_path: Path) -> None:
    train(_cfg(tmp_path, "train.max_steps=2", "model.cameras=[front, front_narrow]"))
    out = tmp_path / "models" / "m2.pt"
    meta = export(tmp_path / "last.pt", out, name="m2")
    assert meta["parity_max_abs_diff"] <= 1e-5
    stored, _ = read_extra_files(out)
    names = [i["name"] for i in stored["input_spec"]["inputs"]]
    assert names == [*INPUT_NAMES, "image_front_narrow"]
    x = example_inputs(ModelConfig.from_dict(stored["config"]), 2, seed=3)
    assert torch.jit.load(str(out))(*(x[k] for k in names)).shape == (2, 8, 3)


def test_the_runtime_feeds_a_two_camera_model_its_narrow_image(tmp_path: Path) -> None:
    """The C++ node loads an exported two-camera model (forward with image_front_narrow) and
    plans with it; the synthetic scene's picture stands in for both cameras."""
    import subprocess

    from conftest import binary
    train(_cfg(tmp_path, "train.max_steps=2", "model.cameras=[front, front_narrow]"))
    out = export(tmp_path / "last.pt", tmp_path / "m2.pt", name="m2")
    assert out["input_spec"]["inputs"][-1]["name"] == "image_front_narrow"
    run = subprocess.run([str(binary("sng_planner")), "--benchmark", "--iterations", "5",
                          "--model", str(tmp_path / "m2.pt")], capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stderr
    assert "model 'm2'" in run.stdout


def test_a_closed_loop_renders_the_narrow_camera_for_a_model_that_reads_it(tmp_path: Path) -> None:
    from sng.eval.model_planner import TorchScriptPlanner
    from sng.training.export import model_cameras
    train(_cfg(tmp_path, "train.max_steps=1", "model.cameras=[front, front_narrow]"))
    export(tmp_path / "last.pt", tmp_path / "m2.pt", name="m2")
    assert model_cameras(tmp_path / "m2.pt") == ("front", "front_narrow")
    assert TorchScriptPlanner(tmp_path / "m2.pt").cameras == ("front", "front_narrow")
    train(_cfg(tmp_path / "one", "train.max_steps=1"))
    export(tmp_path / "one" / "last.pt", tmp_path / "m1.pt", name="m1")
    assert model_cameras(tmp_path / "m1.pt") == ("front",)


@pytest.mark.parametrize("cameras", ["[front]", "[front, front_narrow]"])
def test_a_light_reading_model_trains_exports_and_plans_from_the_lights(tmp_path: Path,
                                                                        cameras: str) -> None:
    """A model with the traffic-light input (model.lights) warm-started from one without it:
    the checkpoint's weights load, the light encoder is the only part initialised here, and the
    exported file takes ``lights`` as its last input (with and without the narrow camera)."""
    train(_cfg(tmp_path / "base", "train.max_steps=1", f"model.cameras={cameras}"))
    result = train(_cfg(tmp_path / "lit", "train.max_steps=1", "model.lights=true",
                        f"model.cameras={cameras}",
                        f"train.init_from={tmp_path / 'base' / 'last.pt'}"))
    ckpt = load_checkpoint(result["checkpoint"])
    assert ckpt["model_config"]["lights"] is True
    out = tmp_path / "lit.pt"
    meta = export(tmp_path / "lit" / "last.pt", out, name="lit")
    assert meta["parity_max_abs_diff"] <= 1e-5
    names = [i["name"] for i in read_extra_files(out)[0]["input_spec"]["inputs"]]
    narrow = ["image_front_narrow"] if "narrow" in cameras else []
    assert names == [*INPUT_NAMES, *narrow, "lights"]
    cfg = ModelConfig.from_dict(meta["config"])
    x = example_inputs(cfg, 2, seed=3)
    loaded = torch.jit.load(str(out))
    assert loaded(*(x[k] for k in names)).shape == (2, 8, 3)
    # the C++ node loads it: its forward's argument names are the input_spec's
    from conftest import binary
    run = subprocess.run([str(binary("sng_planner")), "--benchmark", "--iterations", "3",
                          "--model", str(out)], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert "model 'lit'" in run.stdout


def test_init_from_names_what_does_not_fit(tmp_path: Path) -> None:
    from sng.models import build_model, preset
    from sng.training.trainer import init_from_checkpoint
    train(_cfg(tmp_path / "base", "train.max_steps=1"))
    base = tmp_path / "base" / "last.pt"
    lit = build_model(preset("tiny", lights=True, vision={"num_layers": 1},
                             decoder={"num_layers": 1}))
    fresh = init_from_checkpoint(lit, base, None)
    assert fresh and all(k.startswith(("light_encoder.", "light_token")) for k in fresh)
    want = load_checkpoint(base)["model"]
    got = lit.state_dict()
    assert all(torch.equal(got[k], v) for k, v in want.items())
    with pytest.raises(ValueError, match="of another shape"):
        init_from_checkpoint(build_model(preset("tiny", vision={"num_layers": 1}, decoder={
            "num_layers": 1, "hidden_size": 96})), base, None)
    with pytest.raises(ValueError, match="token table differs"):
        init_from_checkpoint(lit, base, {"other": "table"})
