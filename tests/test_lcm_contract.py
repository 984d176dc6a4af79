"""The LCM message contract across processes and languages.

Python publishes every project type, the C++ program lcm_echo decodes and re-publishes each, and
Python checks that every field came back exactly. A log written by lcm-logger decodes with
lcm.EventLog, and lcm-spy's own type lookup (run headless, see cpp/tools/java/SpyCheck.java)
names every channel's type with no undecodable message.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import time

import lcm
import pytest
from conftest import BUILD, binary, start_and_wait_ready, stop
from lcm_samples import assert_same, sample_messages

import sng
from sng.bus import Collector, decode, lcm_tool

TYPES = sorted(sample_messages())


def test_every_type_has_a_sample():
    # element types, never alone
    published = set(sng.LCM_TYPES) - {"maneuver_t", "object_t", "traffic_light_t"}
    assert published == set(TYPES)


def test_cpp_round_trip(lcm_url):
    msgs = sample_messages()
    echo = start_and_wait_ready([str(binary("lcm_echo")), "--url", lcm_url, "--prefix", "T_"])
    try:
        lc = lcm.LCM(lcm_url)
        with Collector(lcm_url, [f"T_OUT_{t}" for t in TYPES]) as c:
            for name in TYPES:
                lc.publish(f"T_IN_{name}", msgs[name].encode())
            for name in TYPES:
                (data,) = c.wait(f"T_OUT_{name}", count=1, timeout_s=5.0)
                assert data == msgs[name].encode(), f"{name}: bytes differ after C++ round trip"
                assert_same(msgs[name], type(msgs[name]).decode(data), name)
    finally:
        assert stop(echo) == 0, echo.stderr.read()


def test_lcm_logger_log_decodes_with_eventlog(lcm_url, tmp_path):
    log = tmp_path / "contract.lcmlog"
    msgs = sample_messages(seed=11)
    logger = subprocess.Popen([lcm_tool("lcm-logger"), "--lcm-url", lcm_url, "--force", "--quiet",
                               str(log)])
    try:
        lc = lcm.LCM(lcm_url)
        # The logger has no ready signal: publish a probe until it lands in the file.
        deadline = time.monotonic() + 10.0
        while (not log.exists() or log.stat().st_size == 0) and time.monotonic() < deadline:
            lc.publish("PROBE", msgs["ego_state_t"].encode())
            time.sleep(0.05)
        for name in TYPES:
            lc.publish(name.upper(), msgs[name].encode())
        time.sleep(0.5)
    finally:
        logger.send_signal(signal.SIGINT)
        assert logger.wait(5) == 0
    seen = {}
    for event in lcm.EventLog(str(log), "r"):
        if event.channel != "PROBE":
            seen[event.channel] = decode(event.data)
    for name in TYPES:
        assert name.upper() in seen, f"{name} missing from the log"
        assert_same(msgs[name], seen[name.upper()], name)


@pytest.mark.skipif(shutil.which("java") is None, reason="no Java runtime")
def test_lcm_spy_decodes_every_channel(lcm_url):
    jars = [str(BUILD / "java" / "sng_lcmtypes.jar"), str(BUILD / "java" / "spycheck.jar"),
            os.path.join(os.path.dirname(lcm.LCM_BIN_DIR), "share", "java", "lcm.jar")]
    for j in jars:
        assert os.path.exists(j), f"{j} missing: run 'make build'"
    env = dict(os.environ, CLASSPATH=":".join(jars))
    spy = start_and_wait_ready(["java", "SpyCheck", lcm_url, "3"], env=env)
    msgs = sample_messages()
    lc = lcm.LCM(lcm_url)
    for _ in range(3):
        for name in TYPES:
            lc.publish(f"SPY_{name}", msgs[name].encode())
        time.sleep(0.1)
    out, err = spy.communicate(timeout=20)
    lines = dict(line.split(" ", 1) for line in out.strip().splitlines())
    report = {ln.split()[1]: ln.split()[2] for ln in out.splitlines() if ln.startswith("channel")}
    for name in TYPES:
        assert report.get(f"SPY_{name}") == f"sng.{name}", out + err
    assert lines["undecodable"] == "0", out
