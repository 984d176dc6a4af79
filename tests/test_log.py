"""sng-log on a small recorded log: inputs of a drive along the straight road (with a gap and a
stretch of bad images) planned by the real node with ``--replay``, plus a channel of a foreign
type. Also a log with other channel names, an empty log and a file that is not a log."""

from __future__ import annotations

import json
import subprocess
import sys

import cv2
import lcm
import numpy as np
import pytest
from conftest import binary
from runtime_helpers import save_reference_model

from sng.eval import handmade
from sng.log import plots, reader, summary, video
from sng.runtime import messages

PERIOD_US = 100_000
NUM = 30
GAP_AT = 15  # EGO_STATE at this step is missing: one gap of 200 ms


@pytest.fixture(scope="module")
def planned_log(tmp_path_factory) -> tuple:
    tmp = tmp_path_factory.mktemp("log")
    model = save_reference_model(tmp / "path_follower.pt")
    xy, man = handmade.straight_road()
    image = messages.image_msg(0, rgb=handmade.synthetic_camera_image())
    bad = messages.image_msg(0, rgb=handmade.synthetic_camera_image())
    bad.encoding = 9
    src = tmp / "inputs.lcmlog"
    ev = lcm.EventLog(str(src), "w", overwrite=True)
    t0 = 1_700_000_000_000_000
    for k in range(NUM):
        u = t0 + k * PERIOD_US
        x = 8.0 * k * PERIOD_US * 1e-6
        ev.write_event(u, "ROUTE", messages.route_msg(1, 1, xy, man).encode())
        ev.write_event(u, "OBJECTS", messages.objects_msg(u, np.zeros((0, 10))).encode())
        ev.write_event(u, "TRAFFIC_LIGHTS", messages.traffic_lights_msg(u, []).encode())
        ev.write_event(u, "ROUTE_LANES",
                       messages.route_lanes_msg(u, 1, np.array([[0.0, 100.0, 3.2, 0.0]])).encode())
        im = bad if 20 <= k < 23 else image
        im.utime = u
        ev.write_event(u, "CAMERA_FRONT", im.encode())
        ev.write_event(u, "FOREIGN", b"\x01\x02\x03 not an sng type")
        if k != GAP_AT:
            ev.write_event(u + 1, "EGO_STATE",
                           messages.ego_state_msg(u, x, 0.3, 0.0, 8.0).encode())
    ev.close()
    out = tmp / "planned.lcmlog"
    cfg = tmp / "replay.cfg"
    cfg.write_text("trigger = ego_state\nnum_threads = 1\n")
    subprocess.run([str(binary("sng_planner")), "--replay", str(src), "--out", str(out),
                    "--config", str(cfg), "--model", str(model)], check=True,
                   capture_output=True, timeout=120)
    return out, tmp


def test_reader_finds_roles_by_type_and_counts_channels(planned_log):
    path, _ = planned_log
    log = reader.load(path)
    assert log.role_channels == {r: d for r, (_, d) in reader.ROLES.items()}
    assert log.channels["FOREIGN"].type_name is None
    assert len(log.channels["EGO_STATE"].times_us) == NUM - 1
    assert len(log.messages["trajectory"]) == NUM - 1  # one per ego state (trigger = ego_state)
    assert log.duration_s == pytest.approx((NUM - 1) * PERIOD_US * 1e-6, abs=1e-3)


def test_summary_reports_rates_gaps_statuses_and_latency(planned_log):
    path, _ = planned_log
    s = summary.summarize(reader.load(path))
    ego = s["channels"]["EGO_STATE"]
    assert ego["type"] == "sng.ego_state_t" and ego["count"] == NUM - 1
    assert ego["rate_hz"] == pytest.approx((NUM - 2) / ((NUM - 1) * 0.1), rel=1e-3)
    assert ego["gaps"] == 1 and ego["largest_gaps"][0]["ms"] == pytest.approx(200.0, abs=0.01)
    assert ego["largest_gaps"][0]["at_s"] == pytest.approx((GAP_AT - 1) * 0.1, abs=1e-3)
    assert s["channels"]["ROUTE"]["gaps"] == 0
    assert s["channels"]["FOREIGN"]["type"] is None
    tr = s["trajectory"]
    assert tr["count"] == NUM - 1
    assert tr["status_counts"] == {"OK": NUM - 4, "INVALID_INPUT": 3}
    assert tr["valid"] == NUM - 4
    # --replay stamps a plan at its ego state's time: latency 0 in log time
    lat = s["latency_ego_state_to_trajectory_ms"]
    assert lat["count"] == NUM - 1 and lat["unmatched"] == 0 and lat["max"] == pytest.approx(
        -0.001, abs=0.0011)
    assert s["planner_status"]["cycle_ms"]["count"] == NUM - 1
    assert s["planner_status"]["health_counts"]["ERROR"] == 3
    text = summary.format_text(s)
    assert "EGO_STATE" in text and "INVALID_INPUT 3" in text


def test_cli_summary_plot_and_video(planned_log, tmp_path):
    path, _ = planned_log

    def cli(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "sng.log", *args], capture_output=True,
                              text=True, timeout=300, check=False)

    p = cli("summary", str(path), "--json", str(tmp_path / "s.json"))
    assert p.returncode == 0, p.stderr
    assert json.loads((tmp_path / "s.json").read_text())["trajectory"]["count"] == NUM - 1
    p = cli("plot", str(path), "--out", str(tmp_path / "plots"))
    assert p.returncode == 0, p.stderr
    for name in plots.PLOTS:
        img = cv2.imread(str(tmp_path / "plots" / f"{name}.png"))
        assert img is not None and img.shape[0] > 100, name
        assert img.std() > 5, f"{name}.png is blank"
    p = cli("video", str(path), "--out", str(tmp_path / "v.mp4"))
    assert p.returncode == 0, p.stderr
    written = p.stdout.split(":")[0]
    assert p.stdout.strip().endswith(f"{NUM - 1} frames"), p.stdout
    cap = cv2.VideoCapture(written)
    ok, frame = cap.read()
    n = int(ok)
    while cap.read()[0]:
        n += 1
    cap.release()
    assert ok and n == NUM - 1, (written, n)
    assert frame.shape[1] > frame.shape[0]  # bird's-eye view beside the camera
    bad = cli("summary", str(tmp_path / "s.json"))
    assert bad.returncode == 2 and "sng-log:" in bad.stderr and "Traceback" not in bad.stderr


def test_lateral_offset_is_the_ego_offset_from_the_route(planned_log):
    path, _ = planned_log
    log = reader.load(path)
    ego = plots._ego_series(log)
    off = plots.lateral_offsets(log, ego)
    assert np.allclose(off, 0.3, atol=1e-6)  # the ego drives 0.3 m left of the road's centre
    sng_off = [m.lateral_offset for _, m in log.messages["sng"] if m.valid]
    assert np.allclose(sng_off, 0.3, atol=1e-6)


def test_plan_and_navigation_path_are_drawn_into_the_camera(planned_log):
    path, _ = planned_log
    log = reader.load(path)
    frames = list(video.frames(log, max_frames=3))
    assert len(frames) == 3
    img = video.decode_image(log.messages["image"][0][1])
    cam = video.camera_for(img, None)
    before = img.copy()
    ahead = np.stack([np.linspace(3, 30, 8), np.zeros(8)], 1)
    assert video.draw_path(img, cam, ahead, video.PLAN_RGB) == 8
    changed = np.any(img != before, axis=2)
    # the path is straight ahead: below the horizon, around the image's centre column
    ys, xs = np.nonzero(changed)
    assert changed.sum() > 100 and abs(xs.mean() - img.shape[1] / 2) < 10
    assert ys.min() > img.shape[0] / 2 - 20
    behind = np.stack([np.linspace(-30, -3, 8), np.zeros(8)], 1)
    assert video.draw_path(img.copy(), cam, behind, video.PLAN_RGB) == 0


def test_other_channel_names_empty_and_foreign_files(tmp_path):
    path = tmp_path / "renamed.lcmlog"
    ev = lcm.EventLog(str(path), "w", overwrite=True)
    for k in range(5):
        ev.write_event(k * 50_000, "POSE_A", messages.ego_state_msg(k, k, 0, 0, 1.0).encode())
        ev.write_event(k * 50_000, "POSE_B", messages.ego_state_msg(k, k, 0, 0, 2.0).encode())
    ev.close()
    log = reader.load(path)
    assert log.role_channels == {"ego_state": "POSE_A"}
    assert reader.load(path, channels={"ego_state": "POSE_B"}).messages["ego_state"][0][1].vx == 2
    s = summary.summarize(log)
    assert s["channels"]["POSE_B"]["rate_hz"] == pytest.approx(20.0)
    assert s["trajectory"] == {"count": 0}
    with pytest.raises(ValueError, match="no trajectory_t"):
        video.write_video(log, tmp_path / "none.mp4")
    empty = tmp_path / "empty.lcmlog"
    lcm.EventLog(str(empty), "w", overwrite=True).close()
    assert summary.summarize(reader.load(empty))["events"] == 0
    (tmp_path / "text.lcmlog").write_text("hello")
    with pytest.raises(ValueError, match="not an LCM log|cannot open"):
        reader.load(tmp_path / "text.lcmlog")
    with pytest.raises(ValueError, match="no such log file"):
        reader.load(tmp_path / "missing.lcmlog")
