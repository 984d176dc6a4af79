"""Issue 13's numbered cases against the real ``sng_planner --lcm`` (its cases 1-3 are also unit
tests in cpp/runtime/test/planner_node_test.cc; case 5 is tests/test_runtime_transport.py):

1. a 40-byte route_t with num_points < 0 or an image_t with size < 0 ended the node;
2. one route with num_maneuvers = 1e8 stalled it 4.6 s and took 3.3 GB (an array longer than its
   count: 11-18 GB), SIGINT not honoured meanwhile;
3. ego vx = 1e308 gave valid = 0 but a published braking plan with 5e307, 1e308, inf;
4. a corrupt model file printed ~14 lines of libtorch stack trace after the one-line error;
and ``sng_planner --help`` exited 2.
"""

from __future__ import annotations

import re
import signal
import subprocess
import time

import lcm
import pytest
from conftest import binary
from runtime_helpers import Planner, save_reference_model, write_config

import sng
from sng.bus import Collector
from sng.runtime import fuzz

OK = sng.trajectory_t.STATUS_OK


@pytest.fixture(scope="module")
def model_file(tmp_path_factory) -> str:
    return str(save_reference_model(tmp_path_factory.mktemp("model") / "path_follower.pt"))


def _first(c: Collector, start: int, predicate, timeout_s: float = 5.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        for d in c.raw("TRAJECTORY")[start:]:
            m = sng.trajectory_t.decode(d)
            if predicate(m):
                return m
        time.sleep(0.01)
    raise TimeoutError("no matching trajectory_t")


def _scene(lc: lcm.LCM, scene: fuzz.ValidInput, utime: int, skip: tuple[str, ...] = ()) -> None:
    for ch in ("ROUTE", "OBJECTS", "CAMERA_FRONT", "EGO_STATE"):
        if ch not in skip:
            lc.publish(ch, scene.message(ch, utime).encode())


def _rss_mib(pid: int) -> float:
    return fuzz.rss_kib(pid) / 1024


def test_negative_counts_and_length_attacks_are_rejected_and_the_node_keeps_planning(
        model_file, lcm_url, tmp_path):
    scene = fuzz.ValidInput()
    route = scene.route(1, 1).encode()
    image = scene.image(1).encode()
    neg_points = fuzz._put_i32(route, fuzz.ROUTE_NUM_POINTS, -7)[:40]            # case 1
    neg_size = fuzz._put_i32(image, fuzz.image_size_offset("front"), -1)          # case 1
    num_points = len(scene.xy)
    many = fuzz._put_i32(scene.route(1, 2).encode(),
                         fuzz.route_num_maneuvers_offset(num_points), 100_000_000)  # case 2
    longer = fuzz._put_i32(scene.route(1, 3).encode(), fuzz.ROUTE_NUM_POINTS,
                           num_points - 1)                                         # case 2
    cases = [("ROUTE", neg_points, "route_t.num_points: negative count -7"),
             ("CAMERA_FRONT", neg_size, "image_t.size: negative count -1"),
             ("ROUTE", many, "num_maneuvers: 100000000 exceeds max_route_maneuvers 10000"),
             ("ROUTE", longer, "cannot decode")]
    cfg = write_config(tmp_path / "planner.cfg", lcm_url, rate_hz=20)
    with Planner(model_file, cfg) as planner, Collector(lcm_url, ["TRAJECTORY"]) as c:
        lc = lcm.LCM(lcm_url)
        u = 1_000_000
        _scene(lc, scene, u)
        _first(c, 0, lambda t: t.status == OK, 10.0)
        rss0 = _rss_mib(planner.proc.pid)
        for channel, data, text in cases:
            u += 100_000
            n = len(c.raw("TRAJECTORY"))
            _scene(lc, scene, u, skip=(channel,))
            lc.publish(channel, data)
            bad = _first(c, n, lambda t, text=text: text in t.reason, 3.0)
            assert bad.valid == 0, bad.reason
            assert planner.alive(), text
            # the next good scene plans again
            u += 100_000
            n = len(c.raw("TRAJECTORY"))
            _scene(lc, scene, u)
            _first(c, n, lambda t, u=u: t.status == OK and t.ego_state_utime == u, 3.0)
        assert _rss_mib(planner.proc.pid) - rss0 < 50, "memory grew on a length attack"
        # SIGINT is honoured right after a length attack (it used to wait 5-10 s).
        for _ in range(20):
            lc.publish("ROUTE", many)
        t0 = time.monotonic()
        planner.proc.send_signal(signal.SIGINT)
        assert planner.proc.wait(5) == 0
        assert time.monotonic() - t0 < 2.0
    rejected = [ln for ln in planner.stderr.splitlines() if "rejected message" in ln]
    assert any("negative count -7" in ln for ln in rejected), planner.stderr


def test_huge_ego_values_publish_only_finite_numbers(model_file, lcm_url, tmp_path):
    """Case 3: the published plan of an out-of-range ego state is finite (here: empty)."""
    scene = fuzz.ValidInput()
    cfg = write_config(tmp_path / "planner.cfg", lcm_url, rate_hz=20)
    with Planner(model_file, cfg), Collector(lcm_url, ["TRAJECTORY", "SNG",
                                                       "PLANNER_STATUS"]) as c:
        lc = lcm.LCM(lcm_url)
        _scene(lc, scene, 1_000_000)
        _first(c, 0, lambda t: t.status == OK, 10.0)
        for k, (field, value) in enumerate([("vx", 1e308), ("x", -1e308), ("ax", 1e300),
                                            ("vy", float("inf"))]):
            u = 2_000_000 + k * 100_000
            _scene(lc, scene, u, skip=("EGO_STATE",))
            ego = scene.ego(u)
            setattr(ego, field, value)
            n = len(c.raw("TRAJECTORY"))
            lc.publish("EGO_STATE", ego.encode())
            t = _first(c, n, lambda t, f=field: f"ego_state.{f}" in t.reason, 3.0)
            assert t.valid == 0 and t.status == sng.trajectory_t.STATUS_INVALID_INPUT, t.reason
            assert t.num_poses == 0, "an out-of-range ego state is no place to brake from"
        time.sleep(0.2)
        decoders = {"TRAJECTORY": sng.trajectory_t, "SNG": sng.sng_t,
                    "PLANNER_STATUS": sng.planner_status_t}
        for ch, cls in decoders.items():
            msgs = [cls.decode(d) for d in c.raw(ch)]
            assert msgs
            bad = [f for m in msgs for f in fuzz.non_finite_fields(m)]
            assert not bad, (ch, bad[:5])


def test_corrupt_model_prints_one_line(tmp_path, lcm_url):
    """Case 4: the first line of libtorch's error, the stack trace only with --verbose."""
    import zipfile

    (tmp_path / "random.pt").write_bytes(bytes(range(256)) * 16)
    with zipfile.ZipFile(tmp_path / "zip.pt", "w") as z:
        z.writestr("m/data.pkl", b"garbage")
    save_reference_model(tmp_path / "good.pt")
    good = (tmp_path / "good.pt").read_bytes()
    (tmp_path / "cut.pt").write_bytes(good[: len(good) // 2])
    cfg = write_config(tmp_path / "planner.cfg", lcm_url)
    for name in ("random.pt", "zip.pt", "cut.pt"):
        cmd = [str(binary("sng_planner")), "--lcm", "--config", str(cfg), "--model",
               str(tmp_path / name)]
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=60, check=False)
        assert p.returncode == 3, (name, p.stderr)
        lines = p.stderr.strip().splitlines()
        assert len(lines) == 1, (name, p.stderr)
        assert name in lines[0] and "is not a loadable TorchScript module" in lines[0], lines[0]
        verbose = subprocess.run(cmd + ["--verbose"], capture_output=True, text=True, timeout=60,
                                 check=False)
        assert verbose.returncode == 3
        if "(--verbose: the full error)" in lines[0]:
            assert len(verbose.stderr.strip().splitlines()) > 1, (name, verbose.stderr)


def test_help_exits_0_and_documents_every_option():
    p = subprocess.run([str(binary("sng_planner")), "--help"], capture_output=True, text=True,
                       timeout=30, check=False)
    assert p.returncode == 0 and p.stderr == "", p.stderr
    usage, _, rest = p.stdout.partition("\n\n")
    used = set(re.findall(r"--[a-z-]+", usage)) | {"--verbose"}
    described = {m.group(1) for m in re.finditer(r"^\s+(?:-h, )?(--[a-z-]+)", rest, re.MULTILINE)}
    assert used <= described, sorted(used - described)
    assert {"--lcm", "--replay", "--benchmark", "--print-config", "--config", "--model", "--url",
            "--threads", "--out", "--iterations", "--help"} <= described
    short = subprocess.run([str(binary("sng_planner")), "-h"], capture_output=True, text=True,
                           timeout=30, check=False)
    assert short.returncode == 0 and short.stdout == p.stdout
    bad = subprocess.run([str(binary("sng_planner")), "--colour"], capture_output=True,
                         text=True, timeout=30, check=False)
    assert bad.returncode == 2 and "unknown argument '--colour'" in bad.stderr


def test_print_config_round_trips_the_limits(tmp_path):
    cfg = tmp_path / "limits.cfg"
    cfg.write_text("max_route_points = 5000\nmax_image_bytes = 100000\nmax_abs_speed_mps = 70\n")
    p = subprocess.run([str(binary("sng_planner")), "--print-config", "--config", str(cfg)],
                       capture_output=True, text=True, timeout=30, check=True)
    for line in ("max_route_points = 5000", "max_image_bytes = 100000", "max_abs_speed_mps = 70",
                 "max_route_maneuvers = 10000", "max_objects = 2000",
                 "lcm_recv_buf_bytes = 8388608"):
        assert line in p.stdout.splitlines(), line
    again = tmp_path / "again.cfg"
    again.write_text(p.stdout)
    q = subprocess.run([str(binary("sng_planner")), "--print-config", "--config", str(again)],
                       capture_output=True, text=True, timeout=30, check=True)
    assert q.stdout == p.stdout
