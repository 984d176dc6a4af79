"""Training runs keyed by what decides their weights, trained when missing, reused when done.

A run is (recipe config + the budget's overrides + seed, the training data's manifest hash, the
frozen encoder run it shares, if any). Its key is the sha256 of that identity with the keys that
change no weight left out (IGNORED); its folder is ``<work>/runs/<recipe>-s<seed>-<key[:12]>``:

- ``spec.json``: the identity, the resolved config (``train.out_dir`` = this folder,
  ``train.resume=auto``), written before training starts;
- the trainer's files (``last.pt``, ``best.pt``, ``train.csv``, ``val.csv``, ...);
- ``done.json``: the trainer's result, the CPU and wall seconds of each attempt, written when the
  trainer stopped by itself (cap, plateau); a run without it is continued from ``last.pt``
  (``train.resume=auto``: the trainer's exact resume) the next time it is needed;
- ``export/<command_override>.pt``: the exported TorchScript files (best.pt, else last.pt).

With one job at a time a run trains in this process (``train_in_process``: torch, its compiler
stack and matplotlib are imported once for all runs, not once per run); with several, each run
trains in a subprocess (``python -m sng.experiments.runs RUN_DIR``, one torch thread each). Either
way a SIGTERM reaches the trainer, which writes ``last.pt`` and stops (exit status 143).
"""

from __future__ import annotations

import contextlib
import copy
import hashlib
import json
import os
import resource
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import sng
from sng.experiments.ids import sha256_json
from sng.experiments.specs import COSMETIC_KEYS, PYTHON_DIR, Recipe
from sng.training.config import load_config

RUN_FORMAT = "sng-reproduce-run-1"
# config keys that change no weight: where files go, logging, resume bookkeeping, worker count,
# the image cache (bit-equal to the uncached pipeline, tests/test_training_cache.py), threads,
# the dataset's path (its manifest hash is part of the identity)
IGNORED = ("train.out_dir", "train.resume", "train.progress", "train.log_every",
           "train.checkpoint_every", "train.threads", "data.num_workers", "data.cache",
           "data.cache_dir", "data.root", "model.name")


def _drop(cfg: dict, dotted: str) -> None:
    section, key = dotted.split(".", 1)
    cfg.get(section, {}).pop(key, None)


def identity_config(cfg: dict) -> dict:
    """The config without the keys that change no weight (IGNORED, COSMETIC_KEYS)."""
    out = copy.deepcopy(cfg)
    for key in (*IGNORED, *COSMETIC_KEYS):
        _drop(out, key)
    return out


def manifest_hash(root: str | Path) -> str:
    """sha256 of a dataset's manifest.json (the trainer's data hash)."""
    path = sng.repo_path(root) / "manifest.json"
    if not path.is_file():
        raise ValueError(f"dataset {str(sng.repo_path(root))!r}: no manifest.json (not written "
                         "by sng-world, or still being generated)")
    return "sha256:" + hashlib.sha256(path.read_bytes()).hexdigest()


@dataclass(frozen=True)
class Run:
    recipe: Recipe
    seed: int
    cfg: dict                     # resolved training config (load_config)
    data_hash: str
    encoder: Run | None = None    # the run whose frozen vision tower this one uses
    work: Path = Path(".")

    @property
    def identity(self) -> dict:
        return {"format": RUN_FORMAT, "config": identity_config(self.cfg),
                "data_hash": self.data_hash,
                "frozen_vision_from": self.encoder.key if self.encoder else None}

    @property
    def key(self) -> str:
        return sha256_json(self.identity)

    @property
    def dir(self) -> Path:
        return self.work / "runs" / f"{self.recipe.name}-s{self.seed}-{self.key[:12]}"

    @property
    def done(self) -> bool:
        return (self.dir / "done.json").is_file()

    def result(self) -> dict:
        return json.loads((self.dir / "done.json").read_text())

    def checkpoint(self) -> Path:
        best = self.dir / "best.pt"
        return best if best.is_file() else self.dir / "last.pt"

    def describe(self) -> dict:
        """What the table records of the run."""
        out = {"recipe": self.recipe.name, "config": self.recipe.config, "seed": self.seed,
               "key": self.key, "dir": str(self.dir), "data_hash": self.data_hash,
               "frozen_vision_from": self.encoder.key if self.encoder else None}
        if self.done:
            r = self.result()
            out.update({k: r[k] for k in ("stop_reason", "step", "best_epoch", "best_metric")},
                       train_cpu_s=r["cpu_s"], train_wall_s=r["wall_s"],
                       samples_seen=r.get("samples_seen"))
        return out


def make_run(recipe: Recipe, seed: int, overrides: list[str], work: Path,
             encoder: Run | None = None) -> Run:
    """The run of ``recipe`` at ``seed`` with the budget's ``overrides`` (key=value)."""
    path = PYTHON_DIR / recipe.config
    cfg = load_config(path, [*overrides, f"train.seed={seed}"])
    if cfg["data"]["kind"] != "sng":
        raise ValueError(f"{recipe.config}: data.kind={cfg['data']['kind']!r}; the tables need a "
                         "world dataset (data.kind=sng)")
    run = Run(recipe, seed, cfg, manifest_hash(cfg["data"]["root"]), encoder, Path(work))
    cfg["train"]["out_dir"] = str(run.dir)
    cfg["train"]["resume"] = "auto"
    return run


def write_spec(run: Run) -> None:
    run.dir.mkdir(parents=True, exist_ok=True)
    spec = {"identity": run.identity, "key": run.key, "recipe": run.recipe.name,
            "seed": run.seed, "config": run.cfg,
            "encoder": ({"dir": str(run.encoder.dir), "key": run.encoder.key,
                         "checkpoint": str(run.encoder.checkpoint())} if run.encoder else None)}
    (run.dir / "spec.json").write_text(json.dumps(spec, indent=1, sort_keys=True))


def train_command(run: Run) -> list[str]:
    return [sys.executable, "-m", "sng.experiments.runs", str(run.dir)]


def start_training(run: Run, log: Path | None = None) -> subprocess.Popen:
    """Start (or continue) the run in a subprocess; its output goes to ``<dir>/train.log``."""
    if run.encoder is not None and not run.encoder.done:
        raise ValueError(f"run {run.dir.name}: its encoder run {run.encoder.dir.name} is not "
                         "trained yet")
    write_spec(run)
    log = log or run.dir / "train.log"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(PYTHON_DIR), *filter(None, [os.environ.get("PYTHONPATH")])]))
    with open(log, "a") as f:
        return subprocess.Popen(train_command(run), stdout=f, stderr=subprocess.STDOUT,
                                env=env, cwd=str(PYTHON_DIR))


def train_in_process(run: Run) -> int:
    """Train (or continue) the run in this process, its output appended to ``<dir>/train.log``;
    0 when the trainer stopped by itself, EXIT_SIGNAL (143) after a SIGTERM."""
    if run.encoder is not None and not run.encoder.done:
        raise ValueError(f"run {run.dir.name}: its encoder run {run.encoder.dir.name} is not "
                         "trained yet")
    write_spec(run)
    with open(run.dir / "train.log", "a") as f, contextlib.redirect_stdout(f), \
            contextlib.redirect_stderr(f):
        return worker(run.dir)


def export_file(run: Run, command_override: str = "as_given") -> Path:
    """The run's exported TorchScript file with that command override (exported when missing
    or older than the run's checkpoint)."""
    from sng.training.export import export

    if not run.done:
        raise ValueError(f"run {run.dir.name}: not trained (no done.json)")
    out = run.dir / "export" / f"{command_override}.pt"
    ckpt = run.checkpoint()
    meta = out.with_suffix(".json")
    if out.is_file() and meta.is_file() and json.loads(meta.read_text()).get(
            "source_checkpoint_mtime") == ckpt.stat().st_mtime_ns:
        return out
    name = f"{run.recipe.name}-s{run.seed}" + (
        "" if command_override == "as_given" else f"@{command_override}")
    m = export(ckpt, out, name, command_override=command_override)
    m["source_checkpoint"] = str(ckpt)
    m["source_checkpoint_mtime"] = ckpt.stat().st_mtime_ns
    meta.write_text(json.dumps(m, indent=1))
    return out


# ---- the worker: one run in this process ---------------------------------------------------

def _cpu_s() -> float:
    me, kids = (resource.getrusage(w) for w in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN))
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def worker(run_dir: Path) -> int:
    """Train the run described by ``run_dir/spec.json``; exit 143 after a SIGTERM."""
    from sng.training import trainer
    from sng.training.cli import EXIT_SIGNAL

    spec = json.loads((run_dir / "spec.json").read_text())
    cfg = spec["config"]
    t0, c0 = time.perf_counter(), _cpu_s()
    if spec["encoder"]:
        from sng.experiments.frozen import frozen_vision

        with frozen_vision(cfg, Path(spec["encoder"]["checkpoint"]),
                           run_dir.parent.parent / "tokens"):
            result = trainer.train(cfg)
    else:
        result = trainer.train(cfg)
    attempt = {"wall_s": time.perf_counter() - t0, "cpu_s": _cpu_s() - c0,
               "stop_reason": result["stop_reason"], "step": result["step"]}
    attempts_path = run_dir / "attempts.json"
    attempts = json.loads(attempts_path.read_text()) if attempts_path.is_file() else []
    attempts.append(attempt)
    attempts_path.write_text(json.dumps(attempts, indent=1))
    if result["stop_reason"] == "signal":
        return EXIT_SIGNAL
    done = {**{k: result[k] for k in ("stop_reason", "step", "best_epoch", "best_metric",
                                      "checkpoint", "best")},
            "val": result["val"], "key": spec["key"],
            "samples_seen": result["step"] * int(cfg["train"]["batch_size"]),
            "cpu_s": sum(a["cpu_s"] for a in attempts),
            "wall_s": sum(a["wall_s"] for a in attempts), "attempts": len(attempts)}
    (run_dir / "done.json").write_text(json.dumps(done, indent=1))
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        raise SystemExit("usage: python -m sng.experiments.runs RUN_DIR")
    raise SystemExit(worker(Path(sys.argv[1])))
