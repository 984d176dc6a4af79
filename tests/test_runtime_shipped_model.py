"""The runtime on the shipped model ``models/sng_vla_tiny.pt`` (the file the demo runs).

- Parity: for the same inputs, the C++ planner's trajectory == ``torch.jit.load`` of the same
  file run eagerly in Python, within 1e-4.
- Smoke: the real binary over real LCM with the shipped model drives two scenarios of the
  kinematic closed loop (straight road; stopped car ahead): every plan valid, status OK or
  fallback braking, an SNG published with every trajectory, no collision.

The geometric scenario checks (ends near, stays on route, heading after the turn) use the
reference path follower in test_runtime_planner.py: the shipped model is a learned planner and
its plans are not exact enough for those tolerances (see cpp/runtime/README.md, Tests).
"""

from __future__ import annotations

import json

import pytest
import torch
from runtime_helpers import Planner, write_config
from test_runtime_parity import _planner_vs_eager, assert_cpp_equals_eager
from test_runtime_planner import FALLBACK, OK, all_status, no_collision

import sng
from sng.eval import handmade
from sng.runtime.closed_loop import ClosedLoop, Run, Scenario, failures

SHIPPED = sng.REPO_ROOT / "models" / "sng_vla_tiny.pt"
pytestmark = pytest.mark.skipif(not SHIPPED.exists(), reason=f"{SHIPPED} is not shipped")


def _load_shipped() -> tuple[torch.jit.ScriptModule, dict, dict]:
    extra = {"metadata.json": "", "token_table.json": ""}
    model = torch.jit.load(str(SHIPPED), map_location="cpu", _extra_files=extra).eval()
    return model, json.loads(extra["metadata.json"]), json.loads(extra["token_table.json"])


def test_cpp_planner_equals_python_on_the_shipped_model(tmp_path, lcm_url):
    model, meta, table = _load_shipped()
    plans = _planner_vs_eager(tmp_path, lcm_url, SHIPPED, model, meta, table)
    assert_cpp_equals_eager(plans)


def sng_with_every_plan(run: Run) -> str | None:
    missing = [s.t for s in run.steps if s.sng is None or not s.sng.valid or not s.sng.text]
    return f"no valid SNG with the plans at t = {missing[:5]}" if missing else None


def all_valid(run: Run) -> str | None:
    bad = [(s.t, s.trajectory.reason) for s in run.steps if not s.trajectory.valid]
    return f"invalid plans: {bad[:3]}" if bad else None


def moves_forward(min_m: float):
    def check(run: Run) -> str | None:
        d = float(run.ego[-1, 0] - run.ego[0, 0])
        return None if d >= min_m else f"ego moved {d:.1f} m forward, expected >= {min_m}"
    return check


def _smoke_scenarios() -> list[Scenario]:
    xy, man = handmade.straight_road()
    common = [all_valid, sng_with_every_plan, all_status(OK, FALLBACK), no_collision]
    return [
        Scenario("shipped model, straight road at 8 m/s for 4 s", xy, man, (0.0, 0.0, 0.0, 8.0),
                 4.0, checks=[*common, moves_forward(5.0)]),
        Scenario("shipped model, stopped car 30 m ahead at 8 m/s", xy, man,
                 (0.0, 0.0, 0.0, 8.0), 6.0, objects=handmade.stopped_car(30.0),
                 checks=common),
    ]


@pytest.mark.parametrize("scenario", _smoke_scenarios(), ids=lambda s: s.name)
def test_node_plans_with_the_shipped_model(scenario, lcm_url, tmp_path):
    cfg = write_config(tmp_path / "planner.cfg", lcm_url)
    with Planner(str(SHIPPED), cfg) as planner:
        _, meta, _ = _load_shipped()
        cameras = tuple(i["camera"] for i in meta["input_spec"]["inputs"] if "camera" in i)
        run = ClosedLoop(lcm_url, handmade.synthetic_camera_image(512, 256),
                         extra_cameras=cameras).run(scenario)
        assert planner.alive()
    assert planner.returncode == 0, planner.stderr
    assert not failures(run), "\n".join(failures(run)) + "\n" + planner.stderr
