"""End-to-end tests of ``sng_planner --lcm``: the real binary, real LCM (own URL per test).

Scenarios are data with explicit checks (sng.runtime.closed_loop): straight road, left turn at a
junction, roundabout third exit, stopped car ahead. Robustness: stale pose, garbage and invalid
messages, bad model files, signals, --replay.
"""

from __future__ import annotations

import math
import signal
import subprocess
import time

import lcm
import numpy as np
import pytest
from conftest import binary
from runtime_helpers import Planner, save_reference_model, write_config

import sng
from sng import sample as S
from sng.bus import Collector
from sng.eval import handmade
from sng.eval.simulation import TrackerEgo
from sng.runtime import messages
from sng.runtime.closed_loop import ClosedLoop, Run, Scenario, failures
from sng.vehicle import EGO

OK = sng.trajectory_t.STATUS_OK
FALLBACK = sng.trajectory_t.STATUS_FALLBACK_BRAKE


@pytest.fixture(scope="module")
def model_file(tmp_path_factory) -> str:
    return str(save_reference_model(tmp_path_factory.mktemp("model") / "path_follower.pt"))


# ---- checks (each returns a failure message or None)

def all_status(*allowed: int):
    def check(run: Run) -> str | None:
        bad = sorted({s for s in run.statuses() if s not in allowed})
        return f"statuses {bad} outside {allowed}" if bad else None
    return check


def ends_near(x: float | None, y: float | None, tol_m: float):
    def check(run: Run) -> str | None:
        ex, ey = run.ego[-1, :2]
        if (x is not None and abs(ex - x) > tol_m) or (y is not None and abs(ey - y) > tol_m):
            return f"ego ends at ({ex:.1f}, {ey:.1f}), expected near ({x}, {y}) +/- {tol_m}"
        return None
    return check


def ends_heading(yaw: float, tol_rad: float):
    def check(run: Run) -> str | None:
        err = math.remainder(run.ego[-1, 2] - yaw, 2 * math.pi)
        return f"final heading error {err:.2f} rad" if abs(err) > tol_rad else None
    return check


def stays_on_route(max_offset_m: float):
    def check(run: Run) -> str | None:
        off = [abs(s.sng.lateral_offset) for s in run.steps if s.sng is not None and s.sng.valid]
        if not off:
            return "no valid sng_t received"
        return f"max lateral offset {max(off):.2f} m" if max(off) > max_offset_m else None
    return check


def tbt_seen(action: int, exit_number: int = 0, command: int | None = None):
    def check(run: Run) -> str | None:
        got = [s.sng for s in run.steps if s.sng is not None and s.sng.valid]
        if not any(m.current_action == action and m.roundabout_exit == exit_number for m in got):
            return f"no sng_t with current_action {action} and exit {exit_number}"
        if command is not None and not any(m.command == command for m in got):
            return f"driving command {command} never issued"
        return None
    return check


def status_seen(status: int):
    def check(run: Run) -> str | None:
        return None if status in run.statuses() else f"status {status} never published"
    return check


def no_collision(run: Run) -> str | None:
    from sng import _collision as C

    for step in run.steps:
        x, y, yaw, _ = step.ego
        off = EGO.rear_axle_to_center_m   # the planner's default box is the vehicle's
        ego = C.Box2(x=x + off * math.cos(yaw), y=y + off * math.sin(yaw), yaw=yaw,
                     length=EGO.length_m, width=EGO.width_m)
        for o in run.objects_at(step.t):
            box = C.Box2(x=o[S.OBJ_X], y=o[S.OBJ_Y], yaw=o[S.OBJ_YAW], length=o[S.OBJ_LENGTH],
                         width=o[S.OBJ_WIDTH])
            if C.BoxesOverlap(ego, box):
                return f"ego hits object {int(o[S.OBJ_ID])} at t={step.t:.1f} s"
    return None


def ends_stopped(max_speed: float):
    def check(run: Run) -> str | None:
        v = run.ego[-1, 3]
        return f"final speed {v:.2f} m/s" if v > max_speed else None
    return check


# The reference model aims each plan along the chord to the next 10 m path point, so on a 20 m
# radius it runs up to ~L^2 / 2r = 2.5 m inside the centerline (a property of that model, not of
# the runtime): the turn checks bound the offset at 3 m and check where the ego ends and heads.
TURN_OFFSET_M = 3.0


def _scenarios() -> list[Scenario]:
    straight_xy, straight_man = handmade.straight_road()
    turn_xy, turn_man = handmade.left_turn(turn_x=30.0, radius_m=20.0)
    ring_xy, ring_man = handmade.roundabout_third_exit(cx=40.0, radius_m=20.0)
    # start 10 m before the ring, leave 15 m past the third exit
    ring_s = 10.0 + 1.5 * math.pi * 20.0 + 15.0
    A = sng.maneuver_t
    return [
        Scenario("straight road at 10 m/s for 5 s", straight_xy, straight_man,
                 (0.0, 0.0, 0.0, 10.0), 5.0,
                 checks=[all_status(OK), ends_near(50.0, 0.0, 2.5), stays_on_route(0.3)]),
        Scenario("left turn at a junction", turn_xy, turn_man, (0.0, 0.0, 0.0, 7.0), 9.0,
                 checks=[all_status(OK), tbt_seen(A.ACTION_TURN_LEFT, 0, sng.sng_t.COMMAND_LEFT),
                         ends_heading(math.pi / 2, 0.2), ends_near(50.0, None, 1.5),
                         stays_on_route(TURN_OFFSET_M)]),
        Scenario("roundabout, third exit", ring_xy, ring_man, (10.0, 0.0, 0.0, 6.0),
                 ring_s / 6.0, checks=[all_status(OK), tbt_seen(A.ACTION_ENTER_ROUNDABOUT, 3),
                                       ends_heading(math.pi / 2, 0.2), ends_near(40.0, None, 1.5),
                                       stays_on_route(TURN_OFFSET_M)]),
        Scenario("approaching a stopped car at 10 m/s from 40 m", straight_xy, straight_man,
                 (0.0, 0.0, 0.0, 10.0), 10.0, objects=handmade.stopped_car(40.0),
                 checks=[status_seen(FALLBACK), all_status(OK, FALLBACK), no_collision,
                         ends_stopped(1.0)]),
    ]


@pytest.mark.parametrize("ego_motion", ["exact", "tracker"])
@pytest.mark.parametrize("scenario", _scenarios(), ids=lambda s: s.name)
def test_closed_loop_scenario(scenario, ego_motion, model_file, lcm_url, tmp_path):
    """Each scenario with the ego tracking the plans exactly and with the scorer's tracker
    (sng.eval.simulation.TrackerEgo, the SUMO closed loop's ego_motion="tracker")."""
    # the guard off: the reference model's chords run up to 2.5 m inside a turn (above), out of
    # any lane-wide guard corridor, and the guard would drive the turns instead of the model;
    # these scenarios check the model's plans through the runtime (the guard's: test_runtime_guard)
    cfg = write_config(tmp_path / "planner.cfg", lcm_url, guard_enabled="false")
    with Planner(model_file, cfg) as planner:
        loop = ClosedLoop(lcm_url, handmade.synthetic_camera_image(),
                          ego_motion=None if ego_motion == "exact" else TrackerEgo())
        run = loop.run(scenario)
        assert planner.alive()
    assert planner.returncode == 0, planner.stderr
    assert not failures(run), "\n".join(failures(run)) + "\n" + planner.stderr


# ---- robustness

def _publish_scene(lc, utime: int, ego=(0.0, 0.0, 0.0, 5.0), route=None, image=None,
                   objects=None, skip=()) -> None:
    xy, man = handmade.straight_road()
    msgs = {
        "ROUTE": route or messages.route_msg(1, 1, xy, man),
        "OBJECTS": objects or messages.objects_msg(utime, np.zeros((0, S.OBJECT_COLUMNS))),
        "CAMERA_FRONT": image or messages.image_msg(utime, rgb=handmade.synthetic_camera_image()),
        "EGO_STATE": messages.ego_state_msg(utime, *ego),
    }
    for ch, m in msgs.items():
        if ch not in skip:
            lc.publish(ch, m if isinstance(m, bytes) else m.encode())


def test_stale_pose_gives_invalid_output_and_node_stays_alive(model_file, lcm_url, tmp_path):
    cfg = write_config(tmp_path / "planner.cfg", lcm_url, max_ego_state_age_ms=150)
    with Planner(model_file, cfg) as planner, Collector(lcm_url, ["TRAJECTORY"]) as c:
        lc = lcm.LCM(lcm_url)
        _publish_scene(lc, 1_000_000)
        ok = c.wait("TRAJECTORY", 1, 10.0, lambda d: sng.trajectory_t.decode(d).status == OK)
        assert ok
        start = len(c.raw("TRAJECTORY"))
        # The pose stops; the other inputs keep coming.
        stale = None
        for k in range(200):
            _publish_scene(lc, 1_000_000 + k * 20_000, skip=("EGO_STATE",))
            time.sleep(0.02)
            got = [sng.trajectory_t.decode(d) for d in c.raw("TRAJECTORY")[start:]]
            stale = next((m for m in got if m.status == sng.trajectory_t.STATUS_STALE_INPUT),
                         None)
            if stale:
                break
        assert stale is not None, "no STALE_INPUT trajectory after the pose stopped"
        assert stale.valid == 0 and "ego_state is stale" in stale.reason, stale.reason
        assert planner.alive()
        # The pose comes back: planning resumes.
        n = len(c.raw("TRAJECTORY"))
        _publish_scene(lc, 2_000_000)
        c.wait("TRAJECTORY", 1, 10.0, lambda d: sng.trajectory_t.decode(d).status == OK
               and sng.trajectory_t.decode(d).ego_state_utime == 2_000_000)
        assert len(c.raw("TRAJECTORY")) > n
    assert planner.returncode == 0


def _bad_inputs() -> list[tuple[str, dict, int, str]]:
    """(name, _publish_scene overrides, expected status, text the reason contains)."""
    T = sng.trajectory_t
    far_xy = handmade.straight_road()[0] + np.array([0.0, 500.0])
    far = messages.route_msg(1, 2, far_xy, handmade.straight_road()[1])
    empty = messages.route_msg(1, 3, np.zeros((0, 2)), np.zeros((0, 4)))
    one_point = messages.route_msg(1, 4, np.zeros((1, 2)), np.zeros((0, 4)))
    img = messages.image_msg(1, rgb=handmade.synthetic_camera_image())
    wrong_size = messages.image_msg(1, rgb=handmade.synthetic_camera_image())
    wrong_size.width = 100
    unknown_enc = messages.image_msg(1, rgb=handmade.synthetic_camera_image())
    unknown_enc.encoding = 9
    raw_short = sng.image_t()
    raw_short.width, raw_short.height, raw_short.encoding = 4, 4, sng.image_t.ENCODING_RGB8
    raw_short.data = bytes(47)
    raw_short.size = 47
    corrupt = sng.image_t()
    corrupt.width, corrupt.height, corrupt.encoding = img.width, img.height, img.encoding
    corrupt.data = img.data[:200]
    corrupt.size = 200
    nan_obj = handmade.stopped_car(30.0)
    nan_obj[0, S.OBJ_VX] = float("nan")
    return [
        ("NaN ego x", {"ego": (float("nan"), 0.0, 0.0, 5.0)}, T.STATUS_INVALID_INPUT,
         "ego_state.x: not finite (nan)"),
        ("inf ego speed", {"ego": (0.0, 0.0, 0.0, float("inf"))}, T.STATUS_INVALID_INPUT,
         "ego_state.vx"),
        ("route far away", {"route": far}, T.STATUS_OFF_ROUTE, "off the route"),
        ("empty route", {"route": empty}, T.STATUS_NO_ROUTE, "route.num_points"),
        ("one-point route", {"route": one_point}, T.STATUS_NO_ROUTE, "route.num_points"),
        ("garbage route bytes", {"route": b"\x00garbage" * 8}, T.STATUS_NO_ROUTE,
         "cannot decode"),
        ("wrong image size", {"image": wrong_size}, T.STATUS_INVALID_INPUT,
         "image.width/height"),
        ("unknown image encoding", {"image": unknown_enc}, T.STATUS_INVALID_INPUT,
         "image.encoding"),
        ("raw image too short", {"image": raw_short}, T.STATUS_INVALID_INPUT, "image.size"),
        ("corrupt JPEG", {"image": corrupt}, T.STATUS_INVALID_INPUT, "image.data"),
        ("garbage image bytes", {"image": bytes(range(256))}, T.STATUS_INVALID_INPUT,
         "cannot decode"),
        ("NaN object velocity", {"objects": messages.objects_msg(1, nan_obj)},
         T.STATUS_INVALID_INPUT, "objects[0].vx"),
        ("garbage object bytes", {"objects": b"\xff" * 3}, T.STATUS_INVALID_INPUT,
         "cannot decode"),
    ]


def _wait_new(c: Collector, start: int, predicate, timeout_s: float = 3.0):
    """The first trajectory_t at index >= start on TRAJECTORY that satisfies predicate."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        for d in c.raw("TRAJECTORY")[start:]:
            m = sng.trajectory_t.decode(d)
            if predicate(m):
                return m
        time.sleep(0.01)
    raise TimeoutError("no matching trajectory_t")


def test_bad_messages_give_invalid_output_and_node_keeps_serving(model_file, lcm_url, tmp_path):
    cfg = write_config(tmp_path / "planner.cfg", lcm_url)
    with Planner(model_file, cfg) as planner, Collector(lcm_url, ["TRAJECTORY"]) as c:
        lc = lcm.LCM(lcm_url)
        utime = 1_000_000
        _publish_scene(lc, utime)
        _wait_new(c, 0, lambda t: t.status == OK, timeout_s=10.0)
        for name, overrides, status, text in _bad_inputs():
            utime += 100_000
            n = len(c.raw("TRAJECTORY"))
            _publish_scene(lc, utime, **overrides)
            m = _wait_new(c, n, lambda t: t.status != OK, timeout_s=10.0)
            assert m.valid == 0, name
            assert m.status == status, f"{name}: status {m.status} ({m.reason})"
            assert text in m.reason, f"{name}: reason {m.reason!r}"
            assert planner.alive(), name
            # A good scene afterwards plans again.
            utime += 100_000
            n = len(c.raw("TRAJECTORY"))
            _publish_scene(lc, utime)
            _wait_new(c, n, lambda t, u=utime: t.status == OK and t.ego_state_utime == u,
                      timeout_s=10.0)
    assert planner.returncode == 0
    # One log line per rejected message, not one per cycle.
    rejected = [ln for ln in planner.stderr.splitlines() if "rejected message" in ln]
    # far route and corrupt JPEG are found while planning, not on receipt (a wrong declared size
    # is found on receipt, from the JPEG header)
    assert len(rejected) == len(_bad_inputs()) - 2, planner.stderr


def test_missing_model_fails_at_start_naming_what_was_expected(tmp_path, lcm_url):
    cfg = write_config(tmp_path / "planner.cfg", lcm_url)
    p = subprocess.run([str(binary("sng_planner")), "--lcm", "--config", str(cfg), "--model",
                        str(tmp_path / "none.pt")], capture_output=True, text=True, timeout=60,
                       check=False)
    assert p.returncode == 3
    assert "none.pt" in p.stderr and "expected a TorchScript file" in p.stderr, p.stderr


def test_incompatible_models_fail_at_start(tmp_path, lcm_url):
    import json

    import torch

    class WrongArgs(torch.nn.Module):
        def forward(self, image: torch.Tensor) -> torch.Tensor:
            return image

    save_reference_model(tmp_path / "ok.pt")
    extra = {"metadata.json": "", "token_table.json": ""}
    torch.jit.load(str(tmp_path / "ok.pt"), _extra_files=extra)
    wrong = torch.jit.script(WrongArgs())
    torch.jit.save(wrong, str(tmp_path / "args.pt"), _extra_files=extra)
    torch.jit.save(wrong, str(tmp_path / "noextra.pt"))
    bad_meta = json.loads(extra["metadata.json"])
    del bad_meta["image_preprocessing"]
    ok_model = torch.jit.load(str(tmp_path / "ok.pt"))
    torch.jit.save(ok_model, str(tmp_path / "meta.pt"),
                   _extra_files={"metadata.json": json.dumps(bad_meta),
                                 "token_table.json": extra["token_table.json"]})
    (tmp_path / "text.pt").write_text("not a model")
    cfg = write_config(tmp_path / "planner.cfg", lcm_url)
    cases = {
        "args.pt": "does not match the expected forward(tbt_ids, tbt_mask, path, path_mask, "
                   "command, image, ego)",
        "noextra.pt": "has no extra file 'metadata.json'",
        "meta.pt": "metadata.json: missing key 'image_preprocessing'",
        "text.pt": "is not a loadable TorchScript module",
    }
    for name, text in cases.items():
        p = subprocess.run([str(binary("sng_planner")), "--lcm", "--config", str(cfg), "--model",
                            str(tmp_path / name)], capture_output=True, text=True, timeout=60,
                           check=False)
        assert p.returncode == 3, (name, p.stderr)
        assert text in p.stderr, (name, p.stderr)


def test_bad_config_fails_naming_the_key(tmp_path, model_file):
    cfg = tmp_path / "bad.cfg"
    cfg.write_text("rate_hz = -3\n")
    p = subprocess.run([str(binary("sng_planner")), "--lcm", "--config", str(cfg), "--model",
                        model_file], capture_output=True, text=True, timeout=60, check=False)
    assert p.returncode == 2 and "rate_hz" in p.stderr and "-3" in p.stderr, p.stderr


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signals_exit_cleanly(sig, model_file, lcm_url, tmp_path):
    cfg = write_config(tmp_path / "planner.cfg", lcm_url)
    planner = Planner(model_file, cfg).__enter__()
    time.sleep(0.2)
    planner.proc.send_signal(sig)
    assert planner.proc.wait(5) == 0
    assert "stopped after" in planner.proc.stderr.read()


def _write_input_log(path, stamps: list[int], speed_mps: float = 10.0) -> None:
    """A recorded drive along the straight road: at each stamp route, objects (none) and the
    camera, then (1 us later) the ego state, moving at speed_mps."""
    xy, man = handmade.straight_road()
    image = messages.image_msg(0, rgb=handmade.synthetic_camera_image())
    ev = lcm.EventLog(str(path), "w", overwrite=True)
    for u in stamps:
        image.utime = u
        x = speed_mps * (u - stamps[0]) * 1e-6
        ev.write_event(u, "ROUTE", messages.route_msg(1, 1, xy, man).encode())
        ev.write_event(u, "OBJECTS", messages.objects_msg(u, np.zeros((0, 10))).encode())
        ev.write_event(u, "CAMERA_FRONT", image.encode())
        ev.write_event(u + 1, "EGO_STATE", messages.ego_state_msg(u, x, 0, 0, speed_mps).encode())
    ev.close()


def test_replay_plans_over_a_log(model_file, tmp_path):
    log_in, log_out = tmp_path / "in.lcmlog", tmp_path / "out.lcmlog"
    _write_input_log(log_in, [5_000_000 + k * 100_000 for k in range(30)])  # 3 s at 10 Hz
    cfg = tmp_path / "replay.cfg"
    cfg.write_text("rate_hz = 10\nnum_threads = 1\n")
    start = time.monotonic()
    p = subprocess.run([str(binary("sng_planner")), "--replay", str(log_in), "--out",
                        str(log_out), "--config", str(cfg), "--model", model_file, "--benchmark"],
                       capture_output=True, text=True, timeout=60, check=False)
    assert p.returncode == 0, p.stderr
    assert time.monotonic() - start < 30, "replay is not faster than real time"
    assert "cycle" in p.stdout and "p99_ms" in p.stdout, p.stdout
    channels: dict[str, list] = {}
    for e in lcm.EventLog(str(log_out), "r"):
        channels.setdefault(e.channel, []).append(e)
    assert len(channels["EGO_STATE"]) == 30  # inputs are copied
    trajs = [sng.trajectory_t.decode(e.data) for e in channels["TRAJECTORY"]]
    assert 27 <= len(trajs) <= 30 and len(channels["SNG"]) == len(trajs)
    assert len(channels["PLANNER_STATUS"]) == len(trajs)
    ok = [t for t in trajs if t.status == OK]
    assert len(ok) >= len(trajs) - 1  # the first tick may come before every input arrived
    for t in ok:
        poses = messages.trajectory_poses(t)
        assert poses.shape == (8, 4) and np.all(np.isfinite(poses))
        assert 15.0 < poses[-1, 0] < 45.0  # ~10 m/s for 4 s along the 40 m path


def test_ego_state_trigger_plans_once_per_ego_state(model_file, lcm_url, tmp_path):
    """trigger = ego_state: no cycles while only the other inputs arrive; then exactly one
    trajectory per ego state, planned from that ego state."""
    cfg = write_config(tmp_path / "planner.cfg", lcm_url, trigger="ego_state")
    with Planner(model_file, cfg) as planner, Collector(lcm_url, ["TRAJECTORY"]) as c:
        lc = lcm.LCM(lcm_url)
        for k in range(5):
            _publish_scene(lc, 1_000_000 + k * 100_000, skip=("EGO_STATE",))
            time.sleep(0.05)
        time.sleep(0.3)
        assert c.raw("TRAJECTORY") == []
        utimes = [2_000_000 + k * 100_000 for k in range(6)]
        for u in utimes:
            _publish_scene(lc, u)
            c.wait("TRAJECTORY", utimes.index(u) + 1, 10.0)
        time.sleep(0.3)
        got = [sng.trajectory_t.decode(d) for d in c.raw("TRAJECTORY")]
        assert [m.ego_state_utime for m in got] == utimes
        assert all(m.status == OK for m in got), [m.reason for m in got]
        assert planner.alive()
    assert planner.returncode == 0


def test_replay_with_ego_state_trigger_plans_at_each_ego_state(model_file, tmp_path):
    log_in, log_out = tmp_path / "in.lcmlog", tmp_path / "out.lcmlog"
    stamps = [5_000_000 + k * 70_000 for k in range(12)]  # 14.3 Hz, not the timer's rate
    _write_input_log(log_in, stamps)
    cfg = tmp_path / "replay.cfg"
    cfg.write_text("trigger = ego_state\nnum_threads = 1\n")
    p = subprocess.run([str(binary("sng_planner")), "--replay", str(log_in), "--out",
                        str(log_out), "--config", str(cfg), "--model", model_file],
                       capture_output=True, text=True, timeout=60, check=False)
    assert p.returncode == 0, p.stderr
    trajs = [sng.trajectory_t.decode(e.data) for e in lcm.EventLog(str(log_out), "r")
             if e.channel == "TRAJECTORY"]
    assert [t.ego_state_utime for t in trajs] == stamps
    assert all(t.status == OK for t in trajs), [t.reason for t in trajs]
