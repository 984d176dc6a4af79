"""Shared pytest fixtures: build paths, one LCM URL (own port) per test, process helpers."""

from __future__ import annotations

import itertools
import os
import subprocess
import time
from pathlib import Path

import pytest
from hypothesis import settings

import sng
from sng import bus
from sng.world import maps

BUILD = sng.build_dir()
BIN = BUILD / "bin"
REPO = sng.REPO_ROOT

_ports = itertools.count(0)

# In CI (CI=true) property tests draw the same examples every run, so a landing is reproducible;
# locally they explore new examples each run.
settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")


@pytest.fixture(scope="session", autouse=True)
def _multicast_route() -> None:
    bus.ensure_multicast_route()


@pytest.fixture(scope="session")
def cross_net() -> Path:
    """The crossing map of the eclipse-sumo wheel's tools/game folder (a small real network with
    a lit junction), used by the user-map tests."""
    path = Path(maps.sumo_home()) / "tools" / "game" / "cross" / "cross.net.xml"
    if not path.is_file():
        pytest.fail(f"{path}: the eclipse-sumo wheel's game map is missing")
    return path


@pytest.fixture
def lcm_url() -> str:
    """A multicast URL with a port of its own: parallel runs and tests do not hear each other."""
    # Spread by process id so that two pytest runs on one machine pick different ports too.
    port = 20000 + (os.getpid() % 400) * 100 + next(_ports) % 100
    return bus.test_url(port)


def binary(name: str) -> Path:
    path = BIN / name
    if not path.exists():
        pytest.fail(f"{path} is missing: run 'make build' first")
    return path


def start_and_wait_ready(cmd: list[str], ready: str = "ready", timeout_s: float = 20.0,
                         **kwargs) -> subprocess.Popen:
    """Start a process and wait until it prints a line containing ``ready`` on stdout."""
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            **kwargs)
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if ready in line:
            return proc
        if not line and proc.poll() is not None:
            raise RuntimeError(f"{cmd[0]} exited {proc.returncode}: {proc.stderr.read()}")
    proc.kill()
    raise TimeoutError(f"{cmd[0]} did not print '{ready}' within {timeout_s} s")


def stop(proc: subprocess.Popen, timeout_s: float = 5.0) -> int:
    """SIGTERM, then wait; SIGKILL (and fail) if it does not exit in time."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
            raise AssertionError(f"{proc.args[0]} ignored SIGTERM for {timeout_s} s") from None
    return proc.returncode
