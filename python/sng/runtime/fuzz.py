"""Hostile input for ``sng_planner --lcm``: a seeded generator of bad messages and a harness that
sends them with valid input at 10 Hz in between and checks what the node publishes.

Categories (``CATEGORIES``), each on the six input channels (``CHANNELS``) unless said
otherwise:

- ``random_bytes``: random length and content; with the channel's fingerprint or without.
- ``wrong_fingerprint``: another project type's valid message, or a valid body under a random
  fingerprint.
- ``truncated`` / ``extended``: a valid message cut at a random byte / with random bytes added.
- ``bad_value``: NaN, +-inf, +-1e308, 1e30, -0.0 or a denormal in one field of every kind
  (doubles, int8 enumerations, ids, sizes, camera name, a light's state and stop line, a route
  lane piece's ends and offsets: non-finite, of the wrong sign, overlapping).
- ``bad_length``: a negative count, a count beyond the limit, a count larger or smaller than the
  array (``length_attack``: counts of ~1e8-2e9 that lcm-gen's decoder would allocate).
- ``degenerate_route``: duplicate points, zero-length routes, reversals, 1e6 m jumps, unsorted
  or out-of-range maneuvers, 100,000 points in 1 m, a route that loops over the ego.
- ``corrupt_image``: bit flips and cuts in the JPEG, a header that disagrees with the declared
  size, raw pixels of the wrong size, unknown encodings, PNG garbage.
- ``huge_image``: up to ``max_image_bytes`` + 1, a large raw image, a JPEG header claiming
  65,000 x 65,000 pixels.
- ``utime``: utimes backwards, 0, negative and far ahead (int64 max).
- ``new_route``: a valid route with a new id on every message.

``run`` (used by tests/test_runtime_fuzz.py and python/benchmarks/runtime_fuzz.py) publishes
bursts of attacks while a process of its own publishes a valid scene at 10 Hz, waits after each
burst for a valid plan made from a valid ego state sent after the burst, and returns a
``FuzzReport``. Times are judged on the node's own clock (trajectory_t.utime, the planning time)
against the wall-clock send times the valid ego states carry as utime: a busy machine that
delays this harness does not count against the node.
"""

from __future__ import annotations

import math
import multiprocessing as mp
import os
import queue
import random
import signal
import struct
import subprocess
import threading
import time
from collections import Counter
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import ClassVar

import cv2
import lcm
import numpy as np

import sng
from sng.enums import Status
from sng.eval import handmade
from sng.runtime import messages

CATEGORIES = ("random_bytes", "wrong_fingerprint", "truncated", "extended", "bad_value",
              "bad_length", "length_attack", "degenerate_route", "corrupt_image", "huge_image",
              "utime", "new_route")
CHANNELS = ("EGO_STATE", "ROUTE", "CAMERA_FRONT", "OBJECTS", "TRAFFIC_LIGHTS", "ROUTE_LANES")
OUTPUTS = ("TRAJECTORY", "SNG", "PLANNER_STATUS")
BAD_DOUBLES = (math.nan, math.inf, -math.inf, 1e308, -1e308, 1e30, -0.0, 5e-324)
MAX_IMAGE_BYTES = 4 * 1024 * 1024  # the node's default max_image_bytes
INT64_MAX = 2**63 - 1

# [bytes] offsets of the counts in the encodings (after the 8-byte fingerprint, lcm_types/*.lcm)
ROUTE_NUM_POINTS = 8 + 24
OBJECTS_NUM = 8 + 8
LIGHTS_NUM = 8 + 8
LANES_NUM = 8 + 16


def route_num_maneuvers_offset(num_points: int) -> int:
    return ROUTE_NUM_POINTS + 4 + 16 * num_points


def image_size_offset(camera_name: str) -> int:
    return 8 + 8 + 4 + len(camera_name.encode()) + 1 + 4 + 4 + 1


def _put_i32(b: bytes, offset: int, v: int) -> bytes:
    return b[:offset] + struct.pack(">i", v) + b[offset + 4:]


# ---- the valid input: a hand-made scene (straight road, ego at 8 m/s, 3 parked cars beside it,
# a green light across the road 60 m ahead and a red one for the crossing road there)

class ValidInput:
    """The valid input the harness publishes at 10 Hz, the messages of one hand-made scene
    (``sng.eval.handmade``); attacks start from copies of it."""

    def __init__(self) -> None:
        xy, man = handmade.straight_road()
        cars = np.concatenate([handmade.stopped_car(20.0 + 15 * i, 6.0, 100 + i)
                               for i in range(3)])
        self.scene = handmade.route_scene("fuzz", xy, man, (0.0, 0.0, 0.0), 8.0, cars)
        self.xy, self.man, self.objects = self.scene.route_xy, self.scene.maneuvers, cars
        self.rgb = handmade.synthetic_camera_image()
        self.jpeg = messages.image_msg(0, rgb=self.rgb).data
        self.lights = [(1, sng.traffic_light_t.STATE_GREEN, 60.0, 0.0, 0.0, 3.2),
                       (2, sng.traffic_light_t.STATE_RED, 63.0, -3.0, math.pi / 2, 3.2)]

    def ego(self, utime: int):
        x, y, yaw = self.scene.ego_pose
        return messages.ego_state_msg(utime, x, y, yaw, self.scene.speed_mps)

    def route(self, utime: int = 1, route_id: int = 1):
        return messages.route_msg(utime, route_id, self.xy, self.man)

    def image(self, utime: int, camera: str = "front"):
        return messages.image_msg(utime, jpeg=self.jpeg, camera_name=camera)

    def object_list(self, utime: int):
        return messages.objects_msg(utime, self.objects)

    def traffic_lights(self, utime: int):
        return messages.traffic_lights_msg(utime, self.lights)

    def route_lanes(self, utime: int, route_id: int = 1):
        """A lane on the left of the whole road, another on the right of its first half."""
        length = float(self.man[-1, 0])
        return messages.route_lanes_msg(utime, route_id, np.array(
            [[0.0, 0.5 * length, 3.2, -3.2], [0.5 * length, length, 3.2, 0.0]]))

    def message(self, channel: str, utime: int):
        return {"EGO_STATE": self.ego, "ROUTE": lambda u: self.route(),
                "CAMERA_FRONT": self.image, "OBJECTS": self.object_list,
                "TRAFFIC_LIGHTS": self.traffic_lights,
                "ROUTE_LANES": self.route_lanes}[channel](utime)


# ---- the attacks

class Attacks:
    """Seeded generator: ``next()`` -> (category, channel, bytes)."""

    def __init__(self, seed: int, scene: ValidInput | None = None) -> None:
        self.rng = random.Random(seed)
        self.scene = scene or ValidInput()
        self.route_ids = 1000
        self.utime = 10**12

    def next(self, category: str | None = None) -> tuple[str, str, bytes]:
        cat = category or self.rng.choice(CATEGORIES)
        channel, data = getattr(self, "_" + cat)()
        return cat, channel, data

    # helpers
    def _channel(self, channels=CHANNELS) -> str:
        return self.rng.choice(channels)

    def _valid(self, channel: str) -> bytes:
        self.utime += 1000
        return self.scene.message(channel, self.utime).encode()

    def _random_bytes(self):
        ch = self._channel()
        n = self.rng.choice((0, 1, 7, 8, 9, 40, self.rng.randrange(0, 4096)))
        body = self.rng.randbytes(n)
        if self.rng.random() < 0.5 and n >= 8:
            body = self._valid(ch)[:8] + body[8:]
        return ch, body

    def _wrong_fingerprint(self):
        ch = self._channel()
        if self.rng.random() < 0.5:
            other = self.rng.choice([c for c in CHANNELS if c != ch])
            return ch, self._valid(other)
        return ch, self.rng.randbytes(8) + self._valid(ch)[8:]

    def _truncated(self):
        ch = self._channel()
        b = self._valid(ch)
        return ch, b[:self.rng.randrange(0, len(b))]

    def _extended(self):
        ch = self._channel()
        return ch, self._valid(ch) + self.rng.randbytes(self.rng.choice((1, 3, 8, 73, 500)))

    def _bad_value(self):
        ch = self._channel()
        self.utime += 1000
        m = self.scene.message(ch, self.utime)
        bad = self.rng.choice(BAD_DOUBLES)
        r = self.rng
        if ch == "EGO_STATE":
            setattr(m, r.choice(("x", "y", "yaw", "vx", "vy", "ax", "ay", "yaw_rate")), bad)
        elif ch == "ROUTE":
            which = r.randrange(5)
            if which == 0:
                m.destination_s = bad
            elif which == 1:
                xs = list(m.x)
                xs[r.randrange(len(xs))] = bad
                m.x = xs
            elif which == 2:
                ys = list(m.y)
                ys[r.randrange(len(ys))] = bad
                m.y = ys
            elif which == 3:
                mv = m.maneuvers[r.randrange(len(m.maneuvers))]
                if r.random() < 0.5:
                    mv.s = bad
                else:
                    setattr(mv, r.choice(("action", "hint", "roundabout_exit")),
                            r.randrange(-128, 128))
            else:
                m.route_id = r.choice((0, -1, INT64_MAX, -INT64_MAX - 1))
        elif ch == "CAMERA_FRONT":
            which = r.randrange(4)
            if which == 0:
                m.width = r.choice((0, -1, 1, 2**31 - 1, -2**31))
            elif which == 1:
                m.height = r.choice((0, -1, 1, 2**31 - 1, -2**31))
            elif which == 2:
                m.encoding = r.randrange(-128, 128)
            else:
                m.camera_name = r.choice(("", "x" * 10000, "\u00e9\u00e8" * 50))
        elif ch == "ROUTE_LANES":
            k = r.randrange(m.num_pieces)
            field = r.choice(("s0", "s1", "left_offset_m", "right_offset_m"))
            values = list(getattr(m, field))
            values[k] = r.choice((bad, -values[k] - 1.0, 1e6))  # non-finite, wrong sign, overlap
            setattr(m, field, values)
        elif ch == "TRAFFIC_LIGHTS":
            tl = m.lights[r.randrange(len(m.lights))]
            if r.random() < 0.8:
                setattr(tl, r.choice(("x", "y", "yaw", "width")), bad)
            else:
                tl.state = r.randrange(-128, 128)
                tl.id = r.choice((0, -1, INT64_MAX))
        else:
            o = m.objects[r.randrange(len(m.objects))]
            if r.random() < 0.8:
                setattr(o, r.choice(("x", "y", "yaw", "length", "width", "height", "vx", "vy")),
                        bad)
            else:
                o.object_class = r.randrange(-128, 128)
                o.id = r.choice((0, -1, INT64_MAX))
        return ch, m.encode()

    def _counts(self, attack: bool):
        """(channel, bytes) with one count replaced."""
        r = self.rng
        huge = (10**8, 4 * 10**8, 2**31 - 1, 1_000_000_007)
        small = (-1, -2**31, 0, 1, 2, 3)
        ch = self._channel()
        self.utime += 1000
        m = self.scene.message(ch, self.utime)
        b = m.encode()
        if ch == "EGO_STATE":  # no counts: a length attack is a longer or shorter message
            return ch, b + bytes(r.randrange(1, 100)) if attack else b[:-r.randrange(1, 8)]
        if ch == "ROUTE":
            off = r.choice((ROUTE_NUM_POINTS, route_num_maneuvers_offset(m.num_points)))
            n = m.num_points if off == ROUTE_NUM_POINTS else m.num_maneuvers
        elif ch == "CAMERA_FRONT":
            off, n = image_size_offset(m.camera_name), m.size
        elif ch == "TRAFFIC_LIGHTS":
            off, n = LIGHTS_NUM, m.num_lights
        elif ch == "ROUTE_LANES":
            off, n = LANES_NUM, m.num_pieces
        else:
            off, n = OBJECTS_NUM, m.num_objects
        if attack:
            v = r.choice(huge)
        else:
            v = r.choice(small + (n - 1, n + 1, n * 2 + 5))
        return ch, _put_i32(b, off, v)

    def _bad_length(self):
        return self._counts(attack=False)

    def _length_attack(self):
        return self._counts(attack=True)

    _route_cache: ClassVar[dict[int, bytes]] = {}

    def _degenerate_route(self):
        r = self.rng
        self.route_ids += 1
        kind = r.randrange(9)
        if kind in (3, 6, 7):  # the long ones: encoded once, a new route_id patched in
            if kind not in self._route_cache:
                self._route_cache[kind] = self._degenerate(kind)
            b = self._route_cache[kind]
            return "ROUTE", b[:16] + struct.pack(">q", self.route_ids) + b[24:]
        return "ROUTE", self._degenerate(kind)

    def _degenerate(self, kind: int) -> bytes:
        r = self.rng
        man = self.scene.man.copy()
        if kind == 0:      # two identical points
            xy = np.zeros((2, 2))
        elif kind == 1:    # many identical points
            xy = np.full((r.randrange(3, 500), 2), 5.0)
        elif kind == 2:    # zero-length segments everywhere
            xy = np.repeat(self.scene.xy, 3, axis=0)
        elif kind == 3:    # reversals: back and forth along the road
            xy = np.concatenate([self.scene.xy, self.scene.xy[::-1], self.scene.xy])
        elif kind == 4:    # 1e6 m jumps
            xy = self.scene.xy.copy()
            xy[1::2, 1] += 1e6
        elif kind == 5:    # maneuvers unsorted, negative and beyond the route
            xy = self.scene.xy
            man = np.array([[500.0, 3, 1, 0], [-50.0, 2, 1, 0], [1e6, 8, 7, 5], [10.0, 4, 1, 0]])
        elif kind == 6:    # 100,000 points in 1 m
            t = np.linspace(0.0, 1.0, 100_000)
            xy = np.stack([t, np.zeros_like(t)], 1)
        elif kind == 7:    # loops passing over the ego again and again
            a = np.linspace(0, 20 * math.pi, 2000)
            xy = np.stack([30 * np.sin(a), 30 - 30 * np.cos(a)], 1)
        else:              # one point / none
            xy = np.zeros((r.randrange(0, 2), 2))
        return messages.route_msg(1, self.route_ids, xy, man).encode()

    def _corrupt_image(self):
        r = self.rng
        self.utime += 1000
        m = self.scene.image(self.utime)
        jpeg = bytearray(m.data)
        kind = r.randrange(7)
        if kind == 0:    # bit flips in the body
            for _ in range(r.randrange(1, 50)):
                jpeg[r.randrange(200, len(jpeg))] ^= 1 << r.randrange(8)
        elif kind == 1:  # cut
            jpeg = jpeg[:r.randrange(2, len(jpeg))]
        elif kind == 2:  # the SOF header's size changed (and the declared one with it)
            i = jpeg.find(b"\xff\xc0")
            w, h = r.choice(((65000, 65000), (1, 1), (0, 0), (4096, 4096)))
            if i >= 0:
                jpeg[i + 5:i + 9] = struct.pack(">HH", h, w)
            m.width, m.height = w, h
        elif kind == 3:  # declared size disagrees with the header
            m.width += r.choice((-1, 1, 1000))
        elif kind == 4:  # raw pixels of the wrong size
            m.encoding = r.choice((1, 2))
            jpeg = jpeg[: m.width * m.height * 3 - 1]
        elif kind == 5:  # PNG garbage
            m.encoding = 4
            jpeg = bytearray(b"\x89PNG\r\n\x1a\n" + r.randbytes(r.randrange(0, 300)))
        else:            # unknown encoding
            m.encoding = r.choice((0, 5, 99, -1))
        m.data = bytes(jpeg)
        m.size = len(m.data)
        return "CAMERA_FRONT", m.encode()

    def _huge_image(self):
        r = self.rng
        self.utime += 1000
        m = self.scene.image(self.utime)
        kind = r.randrange(4)
        if kind == 0:    # one byte over max_image_bytes
            m.data = bytes(MAX_IMAGE_BYTES + 1)
        elif kind == 1:  # exactly max_image_bytes of raw pixels (1024 x 1365 x 3 = 4,193,280)
            m.encoding, m.width, m.height = 1, 1024, 1365
            m.data = bytes(1024 * 1365 * 3)
        elif kind == 2:  # a small JPEG whose header claims 65,000 x 65,000 pixels
            jpeg = bytearray(self.scene.jpeg)
            i = jpeg.find(b"\xff\xc0")
            jpeg[i + 5:i + 9] = struct.pack(">HH", 65000, 65000)
            m.data, m.width, m.height = bytes(jpeg), 65000, 65000
        else:            # a real, large JPEG within the pixel limit (decoded)
            m.data, m.width, m.height = self._big_jpeg(), 4096, 2048
        m.size = len(m.data)
        return "CAMERA_FRONT", m.encode()

    _big: bytes | None = None

    def _big_jpeg(self) -> bytes:
        if Attacks._big is None:
            img = np.zeros((2048, 4096, 3), np.uint8)
            img[::64] = 255
            Attacks._big = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, 50])[1].tobytes()
        return Attacks._big

    def _utime(self):
        ch = self._channel()
        u = self.rng.choice((0, -1, -(2**63), INT64_MAX, self.utime - 10**9, 2**62))
        m = self.scene.message(ch, u)
        m.utime = u
        return ch, m.encode()

    def _new_route(self):
        self.route_ids += 1
        return "ROUTE", self.scene.route(self.route_ids, self.route_ids).encode()


# ---- the node under test

def start_node(model: Path, url: str, stderr_path: Path, rate_hz: float = 10.0,
               threads: int = 1) -> subprocess.Popen:
    """``sng_planner --lcm`` on `url` with its stderr in a file (the node logs one line per kind
    of rejection: a pipe nobody reads would fill and block it). Returns once it is ready."""
    cfg = stderr_path.with_suffix(".cfg")
    cfg.write_text(f"lcm_url = {url}\nrate_hz = {rate_hz}\nnum_threads = {threads}\n")
    err = open(stderr_path, "w")  # noqa: SIM115 - the process owns it until it exits
    proc = subprocess.Popen([str(sng.build_dir() / "bin" / "sng_planner"), "--lcm", "--config",
                             str(cfg), "--model", str(model)], stdout=subprocess.PIPE,
                            stderr=err, text=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if "ready" in line:
            return proc
        if not line and proc.poll() is not None:
            break
    raise RuntimeError(f"sng_planner did not start: {stderr_path.read_text()[-2000:]}")


def stop_node(proc: subprocess.Popen, timeout_s: float = 5.0) -> int | None:
    """SIGINT, then its exit code (None when it had to be killed)."""
    if proc.poll() is not None:
        return proc.returncode
    proc.send_signal(signal.SIGINT)
    try:
        return proc.wait(timeout_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
        return None


# ---- checking the outputs

STATUS_NAMES = {int(s): s.name for s in Status}

def non_finite_fields(msg, prefix: str = "") -> list[str]:
    """Names of the float fields of an LCM message (nested, arrays included) that are not finite."""
    bad = []
    for name, typ in zip(msg.__slots__, msg.__typenames__):
        v = getattr(msg, name)
        if typ in ("double", "float"):
            vals = v if isinstance(v, (list, tuple)) else [v]
            bad += [f"{prefix}{name}" for x in vals if not math.isfinite(x)][:1]
        elif typ.startswith("sng."):
            for k, sub in enumerate(v if isinstance(v, (list, tuple)) else [v]):
                bad += non_finite_fields(sub, f"{prefix}{name}[{k}].")
    return bad


def rss_kib(pid: int, key: str = "VmRSS") -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith(key + ":"):
            return int(line.split()[1])
    raise RuntimeError(f"no {key} for pid {pid}")


def reset_peak_rss(pid: int) -> bool:
    """Reset VmHWM (Linux >= 4.0, needs to own the process); False where it cannot."""
    try:
        Path(f"/proc/{pid}/clear_refs").write_text("5")
        return True
    except OSError:
        return False


@dataclass
class FuzzReport:
    seed: int
    messages: int = 0
    per_category: dict = field(default_factory=dict)
    per_channel: dict = field(default_factory=dict)
    bursts: int = 0
    seconds: float = 0.0
    outputs: dict = field(default_factory=dict)       # channel -> messages received
    non_finite: list = field(default_factory=list)    # "TRAJECTORY.x" ... (first 20)
    num_non_finite: int = 0
    undecodable_outputs: int = 0
    # [s] burst end -> the node's planning time of its first valid plan from an ego state sent
    # after the burst (both on this machine's wall clock: the valid ego states carry their send
    # time as utime, trajectory_t.utime is the node's planning time)
    recovery_s_max: float = 0.0
    recovery_s_p99: float = 0.0
    not_recovered: int = 0          # bursts without a valid plan 1.5 x recovery_timeout_s after
                                    # the first valid ego state sent after them
    publisher_starved: int = 0      # bursts after which no valid ego state went out for 10 s
    publisher_lag_s_max: float = 0.0                  # burst end -> the next valid ego sent
    # [s] the node's part: that first valid ego state after the burst -> the valid plan (the
    # target; the lag before it is this machine's scheduling of the publisher)
    node_recovery_s_max: float = 0.0
    node_recovery_s_p99: float = 0.0
    node_gap_s_max: float = 0.0                       # longest gap between planning times
    receive_gap_s_max: float = 0.0                    # the same as this process received them
    cycle_ms_max: float = 0.0                         # planner_status_t.cycle_ms
    slowest_cycle: dict = field(default_factory=dict)  # its stages [ms] and status message
    statuses: dict = field(default_factory=dict)
    alive: bool = True
    exit_code: int | None = None
    rss_idle_mib: float = 0.0
    rss_peak_mib: float = 0.0                         # VmHWM from the start of the fuzz
    rss_peak_over_idle_mib: float = 0.0
    peak_reset: bool = False
    log_lines: int = 0

    def failures(self, recovery_s: float = 1.0, rss_over_idle_mib: float = 100.0) -> list[str]:
        out = []
        if not self.alive or self.exit_code not in (None, 0):
            out.append(f"node died or exited {self.exit_code}")
        if self.num_non_finite:
            out.append(f"{self.num_non_finite} non-finite numbers published: {self.non_finite[:5]}")
        if self.undecodable_outputs:
            out.append(f"{self.undecodable_outputs} undecodable outputs")
        if self.not_recovered or self.node_recovery_s_max > recovery_s:
            out.append(f"node recovery max {self.node_recovery_s_max:.3f} s, "
                       f"{self.not_recovered} bursts without a valid plan")
        if self.node_gap_s_max > recovery_s:
            out.append(f"node did not plan for {self.node_gap_s_max:.2f} s (hang)")
        if self.rss_peak_over_idle_mib > rss_over_idle_mib:
            out.append(f"peak RSS {self.rss_peak_over_idle_mib:.1f} MiB over idle")
        return out

    def as_dict(self) -> dict:
        return asdict(self)


def publish_valid(url: str, rate_hz: float, stop, sent) -> None:
    """The valid scene at `rate_hz` until `stop` is set; each ego state's utime is its send time
    [us, wall clock], also put on the `sent` queue. Runs in a process of its own, so that
    generating attacks (which holds the GIL) does not delay it."""
    scene = ValidInput()
    lc = lcm.LCM(url)
    route = scene.route().encode()
    period = 1.0 / rate_hz
    next_t = time.monotonic()
    while not stop.is_set():
        u = time.time_ns() // 1000
        lc.publish("ROUTE", route)
        lc.publish("OBJECTS", scene.object_list(u).encode())
        lc.publish("CAMERA_FRONT", scene.image(u).encode())
        # a model that reads the narrow front camera plans only with it (the shipped one does)
        lc.publish("CAMERA_FRONT_NARROW", scene.image(u, "front_narrow").encode())
        lc.publish("TRAFFIC_LIGHTS", scene.traffic_lights(u).encode())
        lc.publish("ROUTE_LANES", scene.route_lanes(u).encode())
        u = time.time_ns() // 1000
        lc.publish("EGO_STATE", scene.ego(u).encode())
        sent.put(u)
        next_t += period
        time.sleep(max(0.0, next_t - time.monotonic()))


def run(url: str, pid: int, num_messages: int, seed: int = 0, burst: tuple[int, int] = (1, 100),
        rate_hz: float = 10.0, recovery_timeout_s: float = 1.0, attack_rate_hz: float = 2000.0,
        warmup_s: float = 2.0, categories: tuple[str, ...] = CATEGORIES) -> FuzzReport:
    """Fuzz the node (process `pid`) listening on `url` with `num_messages` attacks."""
    attacks = Attacks(seed)
    rep = FuzzReport(seed=seed)
    lc_out = lcm.LCM(url)
    lock = threading.Lock()
    arrivals: list[float] = []
    plan_utimes: list[int] = []
    valid_plans: list[tuple[int, int]] = []  # (planning utime, ego_state_utime)
    statuses: Counter = Counter()
    outputs: Counter = Counter()
    cycle_ms = [0.0]
    decoders = {"TRAJECTORY": sng.trajectory_t, "SNG": sng.sng_t,
                "PLANNER_STATUS": sng.planner_status_t}

    def on_output(channel: str, data: bytes) -> None:
        now = time.monotonic()
        try:
            m = decoders[channel].decode(data)
        except (ValueError, struct.error):
            rep.undecodable_outputs += 1
            return
        bad = non_finite_fields(m)
        with lock:
            outputs[channel] += 1
            if bad:
                rep.num_non_finite += len(bad)
                rep.non_finite.extend(f"{channel}.{b}" for b in bad[: 20 - len(rep.non_finite)])
            if channel == "PLANNER_STATUS" and m.cycle_ms > cycle_ms[0]:
                cycle_ms[0] = float(m.cycle_ms)
                rep.slowest_cycle = {"cycle_ms": round(m.cycle_ms, 2),
                                     "stages_ms": {n: round(v, 2) for n, v in
                                                   zip(m.stage_names, m.stage_ms)},
                                     "message": m.message[:160]}
            if channel == "TRAJECTORY":
                arrivals.append(now)
                plan_utimes.append(int(m.utime))
                statuses[int(m.status)] += 1
                if m.valid:
                    valid_plans.append((int(m.utime), int(m.ego_state_utime)))

    for ch in OUTPUTS:
        lc_out.subscribe(ch, on_output)
    stop = threading.Event()

    def receive() -> None:
        while not stop.is_set():
            lc_out.handle_timeout(20)

    ctx = mp.get_context("spawn")
    pub_stop, sent_q = ctx.Event(), ctx.Queue()
    publisher = ctx.Process(target=publish_valid, args=(url, rate_hz, pub_stop, sent_q),
                            daemon=True)
    publisher.start()
    receiver = threading.Thread(target=receive, daemon=True)
    receiver.start()
    sent_egos: list[int] = []

    def drain() -> None:
        while True:
            try:
                sent_egos.append(sent_q.get_nowait())
            except queue.Empty:
                return

    time.sleep(warmup_s)
    rep.rss_idle_mib = rss_kib(pid) / 1024
    rep.peak_reset = reset_peak_rss(pid)
    lc_in = lcm.LCM(url)
    recoveries: list[float] = []
    node_recoveries: list[float] = []
    lags: list[float] = []
    per_cat: Counter = Counter()
    per_ch: Counter = Counter()
    rng = random.Random(seed + 1)
    start = time.monotonic()
    start_us = time.time_ns() // 1000
    sent = 0
    while sent < num_messages:
        n = min(num_messages - sent, rng.randint(*burst))
        for _ in range(n):
            cat, ch, data = attacks.next(rng.choice(categories))
            lc_in.publish(ch, data)
            per_cat[cat] += 1
            per_ch[ch] += 1
            time.sleep(1.0 / attack_rate_hz)
        sent += n
        rep.bursts += 1
        t_end_us = time.time_ns() // 1000
        # Wait for the first valid plan from an ego state sent after the burst: until one
        # comes, or recovery_timeout_s after the first valid ego state sent after the burst (the
        # node's verdict), or 10 s without such an ego state (this machine starved the publisher).
        found, after, hard = None, [], time.monotonic() + 10.0
        while found is None and time.monotonic() < hard:
            time.sleep(0.005)
            with lock:
                found = next((pu for pu, eu in valid_plans[-50:] if eu > t_end_us), None)
            drain()
            after = [u for u in sent_egos[-200:] if u > t_end_us]
            if after and time.time_ns() // 1000 > after[0] + 1.5e6 * recovery_timeout_s:
                break
        if after:
            lags.append((after[0] - t_end_us) * 1e-6)
        if found is not None:
            recoveries.append((found - t_end_us) * 1e-6)
            if after:
                node_recoveries.append((found - after[0]) * 1e-6)
        elif after:
            rep.not_recovered += 1
        else:
            rep.publisher_starved += 1
        if not os.path.exists(f"/proc/{pid}"):
            rep.alive = False
            break
    rep.seconds = time.monotonic() - start
    rep.messages = sent
    try:
        rep.rss_peak_mib = rss_kib(pid, "VmHWM") / 1024
    except (OSError, RuntimeError):
        rep.alive = False
    rep.rss_peak_over_idle_mib = rep.rss_peak_mib - rep.rss_idle_mib
    time.sleep(0.3)
    pub_stop.set()
    publisher.join(timeout=5.0)
    if publisher.is_alive():
        publisher.kill()
    stop.set()
    receiver.join(timeout=2.0)
    with lock:
        node_t = np.array([u for u in plan_utimes if u >= start_us], dtype=np.int64)
        rep.node_gap_s_max = float(np.diff(node_t).max()) * 1e-6 if len(node_t) > 1 else math.inf
        arr = np.array([t for t in arrivals if t >= start])
        rep.receive_gap_s_max = float(np.diff(arr).max()) if len(arr) > 1 else math.inf
        rep.statuses = {STATUS_NAMES.get(k, str(k)): v for k, v in sorted(statuses.items())}
        rep.outputs = dict(outputs)
        rep.cycle_ms_max = cycle_ms[0]
    rep.per_category = dict(per_cat)
    rep.per_channel = dict(per_ch)
    if recoveries:
        rep.recovery_s_max = float(max(recoveries))
        rep.recovery_s_p99 = float(np.percentile(recoveries, 99))
    if lags:
        rep.publisher_lag_s_max = float(max(lags))
    if node_recoveries:
        rep.node_recovery_s_max = float(max(node_recoveries))
        rep.node_recovery_s_p99 = float(np.percentile(node_recoveries, 99))
    return rep
