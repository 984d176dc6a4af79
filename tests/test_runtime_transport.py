"""Issue 13 case 5: messages larger than the kernel's UDP receive buffer (212,992 bytes by default)
were lost without a word. The project's URLs ask for RECV_BUF_BYTES (sng.bus, sng_planner's
lcm_recv_buf_bytes); these tests check that the largest inputs arrive at the node."""

from __future__ import annotations

import lcm
import numpy as np
import pytest
from runtime_helpers import Planner, save_reference_model, write_config

import sng
from sng import bus
from sng import sample as S
from sng.bus import Collector
from sng.eval import handmade
from sng.runtime import messages


@pytest.fixture(scope="module")
def model_file(tmp_path_factory) -> str:
    return str(save_reference_model(tmp_path_factory.mktemp("model") / "path_follower.pt"))


def test_urls_ask_for_the_receive_buffer():
    url = bus.test_url(7700)
    assert url == f"udpm://239.255.76.67:7700?ttl=0&recv_buf_size={bus.RECV_BUF_BYTES}"
    assert bus.with_recv_buf("udpm://239.255.76.67:7667") == (
        f"udpm://239.255.76.67:7667?recv_buf_size={bus.RECV_BUF_BYTES}")
    assert bus.with_recv_buf(url, 1000) == url  # the URL's own value wins
    assert bus.with_recv_buf("memq://") == "memq://"
    assert bus.with_recv_buf("udpm://239.255.76.67:7667?ttl=0", 0).endswith("ttl=0")


def _long_route(num_points: int) -> tuple[np.ndarray, np.ndarray]:
    """A straight road east from x = -20 with `num_points` points (spacing 0.1 m)."""
    x = -20.0 + 0.1 * np.arange(num_points)
    xy = np.stack([x, np.zeros_like(x)], 1)
    man = np.array([[0.1 * (num_points - 1), sng.maneuver_t.ACTION_NONE,
                     sng.maneuver_t.HINT_NONE, 0]])
    return xy, man


def _many_objects(n: int) -> np.ndarray:
    """`n` parked cars in two rows 8 m beside the road (no conflict with the ego's lane)."""
    rows = [handmade.stopped_car(-20.0 + 5.0 * (i // 2), 8.0 if i % 2 else -8.0, 1000 + i)
            for i in range(n)]
    return np.concatenate(rows)


@pytest.mark.parametrize("num_points,num_objects", [(10_000, 500), (100_000, 2_000)])
def test_long_route_and_large_object_list_arrive(model_file, lcm_url, tmp_path, num_points,
                                                 num_objects):
    """10,000 points (160 kB) and 500 objects; then the default limits, 100,000 points (1.6 MB)
    and 2,000 objects (146 kB). The node's plan names the utimes of the messages it used."""
    xy, man = _long_route(num_points)
    route = messages.route_msg(7_000_000, 42, xy, man)
    objs = _many_objects(num_objects)
    assert len(objs) == num_objects and objs[:, S.OBJ_ID].max() == 1000 + num_objects - 1
    image = messages.image_msg(0, rgb=handmade.synthetic_camera_image())
    route_bytes = route.encode()
    assert len(route_bytes) > 16 * num_points
    cfg = write_config(tmp_path / "planner.cfg", lcm_url, rate_hz=10)
    with Planner(model_file, cfg) as planner, Collector(lcm_url, ["TRAJECTORY", "SNG"]) as c:
        assert "recv_buf_size=" in lcm_url
        lc = lcm.LCM(lcm_url)
        got = None
        for k in range(30):
            u = 8_000_000 + k * 100_000
            image.utime = u
            lc.publish("ROUTE", route_bytes)
            lc.publish("OBJECTS", messages.objects_msg(u, objs).encode())
            lc.publish("CAMERA_FRONT", image.encode())
            lc.publish("EGO_STATE", messages.ego_state_msg(u, 0.0, 0.0, 0.0, 5.0).encode())
            try:
                got = c.wait("TRAJECTORY", 1, 0.25, lambda d, u=u: (
                    (t := sng.trajectory_t.decode(d)).route_utime == 7_000_000
                    and t.objects_utime == u and t.valid))
                break
            except TimeoutError:
                continue
        assert got, f"no valid plan from the {num_points}-point route and {num_objects} objects"
        t = sng.trajectory_t.decode(got[0])
        assert t.status == sng.trajectory_t.STATUS_OK, t.reason
        assert planner.alive()
    assert "rejected" not in planner.stderr, planner.stderr


@pytest.mark.parametrize("recv_buf_bytes", [bus.RECV_BUF_BYTES, 0])
def test_largest_messages_survive_a_stalled_receiver_only_with_the_buffer(
        model_file, lcm_url, tmp_path, recv_buf_bytes):
    """The node is stopped (SIGSTOP: a busy machine deschedules it the same way) while a
    1.6 MB route (100,000 points, the default max_route_points) and 2,000 objects are sent; the
    kernel holds them until it runs again only when its buffer is large enough. With
    lcm_recv_buf_bytes = 0 (the OS default, 212,992 bytes here) the route is lost."""
    import os
    import signal
    import time

    with open("/proc/sys/net/core/rmem_default") as f:
        rmem_default = int(f.read())
    rmem_max = bus.kernel_rmem_max() or 0
    if recv_buf_bytes and 2 * rmem_max < recv_buf_bytes:
        pytest.skip(f"net.core.rmem_max {rmem_max} < {recv_buf_bytes // 2}: the buffer is capped")
    if not recv_buf_bytes and rmem_default >= 2_000_000:
        pytest.skip(f"net.core.rmem_default {rmem_default} holds the route anyway")
    xy, man = _long_route(100_000)
    route = messages.route_msg(7_000_000, 43, xy, man).encode()
    objs = messages.objects_msg(1, _many_objects(2_000)).encode()
    image = messages.image_msg(0, rgb=handmade.synthetic_camera_image())
    url = lcm_url.split("&recv_buf_size=")[0]  # the node's own setting decides
    cfg = write_config(tmp_path / "planner.cfg", url, rate_hz=10,
                       lcm_recv_buf_bytes=recv_buf_bytes, max_ego_state_age_ms=1000,
                       max_image_age_ms=1000, max_objects_age_ms=5000)
    with Planner(model_file, cfg) as planner, Collector(lcm_url, ["TRAJECTORY"]) as c:
        lc = lcm.LCM(url)
        os.kill(planner.proc.pid, signal.SIGSTOP)
        try:
            lc.publish("ROUTE", route)
            lc.publish("OBJECTS", objs)
            time.sleep(0.2)
        finally:
            os.kill(planner.proc.pid, signal.SIGCONT)
        for k in range(15):
            u = 8_000_000 + k * 100_000
            image.utime = u
            lc.publish("CAMERA_FRONT", image.encode())
            lc.publish("EGO_STATE", messages.ego_state_msg(u, 0.0, 0.0, 0.0, 5.0).encode())
            time.sleep(0.1)
        plans = [sng.trajectory_t.decode(d) for d in c.raw("TRAJECTORY")]
        assert plans and planner.alive()
    with_route = [t for t in plans if t.route_utime == 7_000_000]
    if recv_buf_bytes:
        assert with_route and with_route[-1].status == sng.trajectory_t.STATUS_OK, (
            plans[-1].reason)
    else:
        assert not with_route, "the route arrived through the OS default buffer"
        assert plans[-1].status == sng.trajectory_t.STATUS_NO_ROUTE, plans[-1].reason
