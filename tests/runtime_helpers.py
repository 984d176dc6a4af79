"""Helpers for the runtime's end-to-end tests: the reference model file, a planner process."""

from __future__ import annotations

import subprocess
from pathlib import Path
from typing import Self

from conftest import binary, start_and_wait_ready, stop

from sng.runtime import path_follower


def write_config(path: Path, url: str, **overrides: object) -> Path:
    """A planner config file: the test URL, 50 Hz, then `overrides` (key = value)."""
    values: dict[str, object] = {"lcm_url": url, "rate_hz": 50, "num_threads": 1}
    values.update(overrides)
    path.write_text("".join(f"{k} = {v}\n" for k, v in values.items()))
    return path


class Planner:
    """``sng_planner --lcm`` as a context manager; stderr is kept for the checks."""

    def __init__(self, model: Path, config: Path, extra: list[str] | None = None) -> None:
        self.cmd = [str(binary("sng_planner")), "--lcm", "--config", str(config), "--model",
                    str(model), *(extra or [])]
        self.proc: subprocess.Popen | None = None
        self.stderr = ""

    def __enter__(self) -> Self:
        self.proc = start_and_wait_ready(self.cmd, ready="ready")
        return self

    def alive(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def __exit__(self, *exc: object) -> None:
        assert self.proc is not None
        self.returncode = stop(self.proc)
        self.stderr = self.proc.stderr.read()


def save_reference_model(path: Path, **kwargs: object) -> Path:
    path_follower.save(path, **kwargs)
    return path
