"""The lcm-spy plugin (cpp/tools/java/SngPlanPlugin.java), headless: found on the CLASSPATH by
lcm-spy's own discovery, accepting trajectory_t, sng_t, route_t and traffic_light_list_t only,
started on a desktop the way lcm-spy starts plugins and painting the plan, the navigation path, the
route and the traffic lights' stop lines; and loaded by lcm-spy itself through scripts/lcm-spy (the
launcher ``make spy`` runs)."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import cv2
import lcm
import numpy as np
import pytest

import sng

JAVA = Path(sng.build_dir()) / "java"
SHARE = Path(os.path.realpath(lcm.LCM_BIN_DIR)).parent / "share" / "java"


def _classpath() -> list[str]:
    jars = [SHARE / "lcm.jar", *sorted(SHARE.glob("jchart2d-*.jar")),
            *sorted(SHARE.glob("xmlgraphics-*.jar")), *sorted(SHARE.glob("jide-*.jar")),
            JAVA / "sng_lcmtypes.jar", JAVA / "sng_spy_plugin.jar"]
    for j in jars:
        if not j.exists():
            pytest.fail(f"{j} is missing: run 'make build' first")
    return [str(j) for j in jars]


def test_plugin_is_found_accepts_four_types_and_paints_them(tmp_path):
    if shutil.which("java") is None:
        pytest.skip("no java")
    out = tmp_path / "view.png"
    cp = _classpath()
    # As lcm-spy's launcher runs it: the project jars both in CLASSPATH and on the class path.
    env = dict(os.environ, CLASSPATH=":".join(cp[-2:]))
    p = subprocess.run(["java", "-Djava.awt.headless=true", "-cp", ":".join(cp),
                        "SpyPluginCheck", str(out)], env=env, capture_output=True, text=True,
                       timeout=120, check=False)
    assert p.returncode == 0, p.stdout + p.stderr
    lines = p.stdout.splitlines()
    plugins = [ln for ln in lines if ln.startswith("plugin SngPlanPlugin")]
    assert len(plugins) == 2 and sum("inactive" in ln for ln in plugins) == 1, lines
    handles = dict(ln.split()[1:] for ln in lines if ln.startswith("handles "))
    assert handles == {"sng.trajectory_t": "true", "sng.sng_t": "true", "sng.route_t": "true",
                       "sng.traffic_light_list_t": "true", "sng.ego_state_t": "false",
                       "sng.image_t": "false", "sng.object_list_t": "false",
                       "sng.planner_status_t": "false"}
    assert "action SNG 2-D view" in lines and "frames 4" in lines
    counts = next(ln for ln in lines if ln.startswith("pixels")).split()[1:]
    pixels = dict(zip(counts[::2], map(int, counts[1::2])))
    assert all(pixels[k] > 100 for k in ("plan", "nav", "route", "ego")), pixels
    img = cv2.imread(str(out))[:, :, ::-1]  # RGB
    # The plan (yellow) turns left: its pixels reach further left of the ego than right.
    xs = np.nonzero(np.all(img == (255, 220, 0), axis=2))[1]
    ego_x = np.nonzero(np.all(img == (40, 200, 40), axis=2))[1].mean()
    assert xs.min() < ego_x - 50 and xs.max() < ego_x + 20
    # Stop lines: the red light 6 m ahead across the road (above the ego, centred on it, wider
    # than tall), the green one on the road turned into (left of the ego, across that road: taller
    # than wide); the yellow light with x = NaN is left out, no light is unknown.
    assert pixels["light_red"] > 100 and pixels["light_green"] > 100, pixels
    assert pixels["light_yellow"] == 0 and pixels["light_unknown"] == 0, pixels
    assert "text lights: 2 (red 1, yellow 0, green 1)" in lines, lines
    ego_rows = np.nonzero(np.all(img == (40, 200, 40), axis=2))[0]
    red_rows, red_cols = np.nonzero(np.all(img == (255, 0, 0), axis=2))
    assert red_rows.max() < ego_rows.min() and abs(red_cols.mean() - ego_x) < 10
    assert np.ptp(red_cols) > 3 * np.ptp(red_rows)
    green_rows, green_cols = np.nonzero(np.all(img == (0, 255, 0), axis=2))
    assert green_cols.max() < ego_x - 50 and np.ptp(green_rows) > 3 * np.ptp(green_cols)
    # Lights without a trajectory or route (world frame, the box around them), and bad lists:
    # num_lights beyond the array draws the array, negative draws nothing, a null element is
    # skipped; none of them throws (the check would exit non-zero).
    world = {ln.split()[1]: dict(zip(ln.split()[2::2], map(int, ln.split()[3::2])))
             for ln in lines if ln.startswith("world ")}
    assert set(world) == {"ok", "long", "negative", "null"}, lines
    assert world["ok"]["light_red"] > 100 and world["ok"]["light_green"] > 100, world
    assert world["long"] == world["ok"], world
    assert world["negative"] == {"light_red": 0, "light_green": 0}, world
    assert world["null"]["light_red"] > 100 and world["null"]["light_green"] == 0, world


def test_lcm_spy_loads_the_plugin(tmp_path, lcm_url):
    for tool in ("Xvfb", "import", "java"):
        if shutil.which(tool) is None:
            pytest.skip(f"no {tool}")
    out = tmp_path / "spy.png"
    script = sng.REPO_ROOT / "scripts" / "lcm-spy"
    p = subprocess.run([str(script), "--screenshot", str(out), "15", "--lcm-url", lcm_url],
                       capture_output=True, text=True, timeout=120, check=False,
                       env=dict(os.environ, SNG_BUILD_DIR=str(sng.build_dir())))
    assert p.returncode == 0, p.stdout + p.stderr
    log = (tmp_path / "spy.log").read_text()
    assert "Found 2 plugins" in log, log
    assert ("SngPlanPlugin (SNG 2-D view of sng.trajectory_t, sng.sng_t, sng.route_t, "
            "sng.traffic_light_list_t)") in log, log
    assert cv2.imread(str(out)) is not None
