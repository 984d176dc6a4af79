"""The README main job (``make demo`` -> scripts/demo.sh -> sng.runtime.demo), short version:
the SUMO world and the real ``sng_planner --lcm`` with the shipped model over real LCM on the
test's own URL, 15 s of simulated time on the default route."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from urllib.parse import urlparse

import cv2
import lcm
import numpy as np
import pytest

import sng
from sng.runtime import demo

SHIPPED = sng.REPO_ROOT / "models" / "sng_vla_tiny.pt"
NODE_CHANNELS = {"TRAJECTORY": sng.trajectory_t, "SNG": sng.sng_t,
                 "PLANNER_STATUS": sng.planner_status_t}
INPUT_CHANNELS = {"EGO_STATE": sng.ego_state_t, "ROUTE": sng.route_t,
                  "CAMERA_FRONT": sng.image_t, "OBJECTS": sng.object_list_t}


def _demo(*args: str, timeout: float = 400.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "sng.runtime.demo", *args], check=False,
                          text=True, capture_output=True, timeout=timeout, cwd=sng.REPO_ROOT)


@pytest.mark.skipif(not SHIPPED.exists(), reason=f"{SHIPPED} is not shipped")
def test_demo_runs_world_and_planner_and_leaves_log_png_video_scores(tmp_path, lcm_url):
    out = tmp_path / "demo"
    port = urlparse(lcm_url).port
    p = _demo("--out", str(out), "--max-seconds", "15", "--port", str(port))
    assert p.returncode == 0, p.stdout + p.stderr
    text = p.stdout
    for pattern in (r"Driving Score \d+\.\d", r"route completion \d+\.\d %",
                    r"PDM score \d+\.\d over \d+ plans", r"route adherence \d+\.\d %",
                    r"LCM log: \S*demo\.lcmlog", "lcm-spy", "lcm-logplayer",
                    r"PNG strip: \S*demo_strip\.png"):
        assert re.search(pattern, text), f"{pattern!r} not printed:\n{text}"
    # the log: every channel the node and the bridge use, each message decodable
    counts: dict[str, int] = {}
    for ev in lcm.EventLog(str(out / "demo.lcmlog"), "r"):
        cls = {**NODE_CHANNELS, **INPUT_CHANNELS}.get(ev.channel)
        if cls is not None:
            cls.decode(ev.data)
            counts[ev.channel] = counts.get(ev.channel, 0) + 1
    assert set(counts) == set(NODE_CHANNELS) | set(INPUT_CHANNELS), counts
    summary = json.loads((out / "demo.json").read_text())
    plans = summary["plans"]
    assert 25 <= plans <= 31, summary   # 15 s at 2 Hz
    assert counts["EGO_STATE"] == plans
    assert counts["TRAJECTORY"] >= plans
    valid = sum(n for s, n in summary["status_counts"].items() if s in ("OK", "FALLBACK_BRAKE"))
    assert summary["invalid"] == 0 and valid >= 0.9 * plans, summary
    cl = summary["closed_loop"]
    assert cl["name"] == demo.DEFAULT_ROUTE
    assert 14.0 <= cl["sim_time_s"] <= 15.1 and 0.0 < cl["completion"] <= 1.0, cl
    assert 0.0 <= summary["pdm"]["pdms"] <= 1.0 and summary["plans_scored"] == valid
    # the printed scores are the recorded ones
    ds = float(re.search(r"Driving Score (\d+\.\d)", text).group(1))
    pdms = float(re.search(r"PDM score (\d+\.\d)", text).group(1))
    assert ds == pytest.approx(100 * cl["driving_score"], abs=0.051)
    assert pdms == pytest.approx(100 * summary["pdm"]["pdms"], abs=0.051)
    strip = cv2.imread(str(out / "demo_strip.png"))
    assert strip is not None and strip.shape[0] == demo.BEV_PX * len(summary["strip_frames"])
    assert strip.shape[1] > demo.BEV_PX and strip.std() > 10.0   # pictures, not a flat fill
    videos = [v for v in (out / "demo.mp4", out / "demo.avi") if v.exists()]
    assert videos, text
    cap = cv2.VideoCapture(str(videos[0]))
    frames = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
    cap.release()
    assert frames == plans


def test_demo_without_the_model_stops_naming_the_file_and_the_command(tmp_path):
    missing = tmp_path / "nope" / "sng_vla_tiny.pt"
    p = _demo("--out", str(tmp_path / "o"), "--model", str(missing), timeout=60)
    assert p.returncode == 2
    assert str(missing) in p.stderr and "ship.py --config configs/sng_vla_tiny.yaml" in p.stderr
    assert not (tmp_path / "o").exists()   # nothing ran, no other model stood in


@pytest.mark.parametrize("args, message", [
    (["--route", "nowhere"], "--route: unknown route 'nowhere'"),
    (["--max-seconds", "nan"], "--max-seconds: must be a positive number, got nan"),
    (["--max-seconds", "-1"], "--max-seconds: must be a positive number, got -1"),
])
def test_demo_rejects_bad_arguments_naming_them(tmp_path, args, message):
    p = _demo("--out", str(tmp_path / "o"), *args, timeout=60)
    assert p.returncode == 2 and message in p.stderr, p.stderr


def test_strip_text_is_drawn_once_per_line_within_its_width():
    """Each status line lands where OpenCV measures it (no copy of another width beside it):
    every lit pixel of a line's row lies within the text's measured extent, on a darker band."""
    from sng.runtime.demo import (
        TEXT_BAND_ALPHA,
        TEXT_FONT,
        TEXT_LINE_PX,
        TEXT_SCALE,
        draw_text_lines,
    )

    lines = [("t= 43.1 s  v= 4.9 m/s  GUARD drove  FALLBACK_BRAKE", (80, 170, 255)),
             ("guard: model plan leaves the route corridor: pose 7 is 2.01 m", (255, 255, 255))]
    img = np.full((80, 600, 3), 180, np.uint8)
    draw_text_lines(img, lines, (10, 18))
    band = int(180 * (1.0 - TEXT_BAND_ALPHA))
    for k, (line, _) in enumerate(lines):
        (w, h), base = cv2.getTextSize(line, TEXT_FONT, TEXT_SCALE, 1)
        y = 18 + TEXT_LINE_PX * k
        row = img[y - h:y + base].astype(int)
        text_px = (np.abs(row - 180) > 30) & (np.abs(row - band) > 30)  # neither band nor picture
        lit = np.nonzero(text_px.any(axis=(0, 2)))[0]
        assert len(lit) > 0, f"line {k} not drawn"
        assert lit.min() >= 10 - 1 and lit.max() <= 10 + w + 1, (k, lit.min(), lit.max(), w)
    assert (img[8:30, 7:9] == band).all(), "no darker band behind the text"
    assert img[60:, 500:].min() == 180, "the band covers more than the text"


def test_recording_planner_binds_the_world_to_its_node_planner():
    """RecordingPlanner.bind_world starts the inner CppPlanner's route as well (per-route counts,
    noise seed, utimes), not only its own raster."""

    class Bus:
        def subscribe(self, channel, handler):
            return None

    class Inner:
        name, cameras, lc = "node", ("front",), Bus()

        def __init__(self):
            self.bound = []

        def bind_world(self, world):
            self.bound.append(world)

    class Cache:
        def raster(self, path):
            return f"raster of {path}"

    class World:
        cache, spec = Cache(), type("Spec", (), {"map_path": "m.net.xml"})()

    inner, world = Inner(), World()
    rec = demo.RecordingPlanner(inner)
    rec.bind_world(world)
    assert inner.bound == [world]
    assert rec.raster == "raster of m.net.xml"
