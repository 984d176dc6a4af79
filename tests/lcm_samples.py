"""One message of every project LCM type, filled with non-trivial values, and a deep compare."""

from __future__ import annotations

import math
import random

import sng


def _doubles(rng: random.Random, n: int) -> list[float]:
    # Values that catch truncation to float32, sign and exponent mistakes.
    base = [1.0 / 3.0, -2.5e-300, 1.7976931348623157e308, -123456.789012345678, 2.0 ** -1074]
    return [base[i] if i < len(base) else rng.uniform(-1e4, 1e4) for i in range(n)]


def sample_messages(seed: int = 7) -> dict[str, object]:
    rng = random.Random(seed)
    out: dict[str, object] = {}

    m = sng.ego_state_t()
    m.utime, m.x, m.y, m.yaw = 1_700_000_000_123_456, 12345.678901, -987.654321, -math.pi + 1e-9
    m.vx, m.vy, m.ax, m.ay, m.yaw_rate = 13.37, -0.25, 1.5e-3, -2.75, 0.3125
    out["ego_state_t"] = m

    r = sng.route_t()
    r.utime, r.route_id, r.destination_s = 1_700_000_000_000_001, -(2**62), 4567.25
    r.num_points = 257
    r.x = _doubles(rng, r.num_points)
    r.y = [rng.uniform(-5e3, 5e3) for _ in range(r.num_points)]
    actions = [sng.maneuver_t.ACTION_TURN_LEFT, sng.maneuver_t.ACTION_ENTER_ROUNDABOUT,
               sng.maneuver_t.ACTION_KEEP_RIGHT]
    hints = [sng.maneuver_t.HINT_ENTER_LEFT_TURN_LANE, sng.maneuver_t.HINT_TAKE_ROUNDABOUT_EXIT,
             sng.maneuver_t.HINT_EXIT_HIGHWAY]
    for i, (a, h) in enumerate(zip(actions, hints)):
        mv = sng.maneuver_t()
        mv.s, mv.action, mv.hint, mv.roundabout_exit = 100.5 * (i + 1), a, h, 3 if i == 1 else 0
        r.maneuvers.append(mv)
    r.num_maneuvers = len(r.maneuvers)
    out["route_t"] = r

    im = sng.image_t()
    im.utime, im.camera_name, im.width, im.height = 42, "front_\u00e9\u6771", 7, 5
    im.encoding = sng.image_t.ENCODING_BGR8
    im.data = bytes(rng.randrange(256) for _ in range(7 * 5 * 3))[:-2] + b"\x00\xff"
    im.size = len(im.data)
    out["image_t"] = im

    ol = sng.object_list_t()
    ol.utime = 99
    for i in range(4):
        o = sng.object_t()
        o.id, o.object_class = 10**15 + i, [1, 2, 3, 4][i]
        o.x, o.y, o.yaw = rng.uniform(-100, 100), rng.uniform(-100, 100), rng.uniform(-3, 3)
        o.length, o.width, o.height = 4.5 + i, 1.8, 1.5 + 0.1 * i
        o.vx, o.vy = rng.uniform(-20, 20), -1e-12
        ol.objects.append(o)
    ol.num_objects = len(ol.objects)
    out["object_list_t"] = ol

    tl = sng.traffic_light_list_t()
    tl.utime = 1_700_000_000_300_000
    for i, state in enumerate((sng.traffic_light_t.STATE_RED, sng.traffic_light_t.STATE_YELLOW,
                               sng.traffic_light_t.STATE_GREEN, sng.traffic_light_t.STATE_UNKNOWN)):
        light = sng.traffic_light_t()
        light.id, light.state = 2**40 + i, state
        light.x, light.y = rng.uniform(-1e4, 1e4), -2.5e-300 if i == 0 else rng.uniform(-1e4, 1e4)
        light.yaw, light.width = -math.pi + 1e-9 * i, 3.2 + 1e-12 * i
        tl.lights.append(light)
    tl.num_lights = len(tl.lights)
    out["traffic_light_list_t"] = tl

    rl = sng.route_lanes_t()
    rl.utime, rl.route_id, rl.num_pieces = 1_700_000_000_400_000, -(2**62), 3
    rl.s0, rl.s1 = [0.0, 12.5, 1e-300], [12.5, 98.25, 4567.25]
    rl.left_offset_m, rl.right_offset_m = [3.2, 0.0, 3.35 + 1e-12], [0.0, -3.2, -2.5e-300]
    out["route_lanes_t"] = rl

    t = sng.trajectory_t()
    t.utime, t.ego_state_utime, t.route_utime, t.image_utime, t.objects_utime = 5, 4, 3, 2, 1
    t.valid, t.status, t.reason = 0, sng.trajectory_t.STATUS_FALLBACK_BRAKE, "predicted collision"
    t.origin_x, t.origin_y, t.origin_yaw = 1.25, -2.5, 0.75
    t.num_poses = 8
    t.x = [2.0 * (i + 1) + 1e-7 for i in range(8)]
    t.y = [-0.01 * i * i for i in range(8)]
    t.yaw = [-0.002 * i for i in range(8)]
    t.t = [0.5 * (i + 1) for i in range(8)]
    out["trajectory_t"] = t

    s = sng.sng_t()
    s.utime, s.ego_state_utime, s.route_utime, s.valid = 11, 10, 9, 1
    s.route_s, s.lateral_offset, s.heading_error, s.off_route = 123.5, -0.375, 0.0625, 0
    s.spacing, s.num_points = 10.0, 4
    s.x, s.y, s.mask = [10.0, 20.0, 29.9, 39.5], [0.0, 0.5, 2.0, 4.5], [1, 1, 1, 0]
    s.current_action = sng.maneuver_t.ACTION_TURN_LEFT
    s.current_distance, s.current_time = 35.0, 4.2
    s.next_action, s.hint, s.roundabout_exit = sng.maneuver_t.ACTION_ENTER_ROUNDABOUT, 7, 3
    s.text = "In 35 m (4 s), turn left. Then enter the roundabout. Hint: take the 3rd exit."
    s.command = sng.sng_t.COMMAND_LEFT
    out["sng_t"] = s

    p = sng.planner_status_t()
    p.utime, p.cycle, p.health = 77, 123456789, sng.planner_status_t.HEALTH_DEGRADED
    p.last_status, p.message = sng.trajectory_t.STATUS_FALLBACK_BRAKE, "fallback: braking"
    p.ego_state_age_ms, p.route_age_ms, p.image_age_ms, p.objects_age_ms = 1.5, 2000.25, -1.0, 33.3
    p.stage_names = ["sng", "preprocess", "model", "collision", "publish"]
    p.stage_ms = [0.01, 0.9, 15.5, 0.2, 0.05]
    p.num_stages, p.cycle_ms = 5, 16.66
    p.num_invalid, p.num_fallback = 3, 1
    out["planner_status_t"] = p

    e = sng.explanation_t()
    e.utime, e.plan_utime, e.valid = 1_700_000_000_200_000, 1_700_000_000_100_000, 1
    e.question_type, e.question = "decision", "What should the ego vehicle do next, and why?"
    e.answer = "Slow down because the light ahead is red, 24 m away. Keep the lane."
    e.reason, e.num_tokens, e.truncated, e.generate_ms = "", 17, 0, 41.25
    out["explanation_t"] = e
    return out


def assert_same(a, b, path: str = "msg") -> None:
    """Field-by-field equality of two LCM messages (recursing into nested types and lists)."""
    if hasattr(a, "__slots__"):
        assert type(a) is type(b), f"{path}: {type(a).__name__} != {type(b).__name__}"
        for field in a.__slots__:
            assert_same(getattr(a, field), getattr(b, field), f"{path}.{field}")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), f"{path}: length {len(a)} != {len(b)}"
        for i, (x, y) in enumerate(zip(a, b)):
            assert_same(x, y, f"{path}[{i}]")
    elif isinstance(a, float):
        assert math.copysign(1, a) == math.copysign(1, b) and (a == b), f"{path}: {a!r} != {b!r}"
    else:
        assert a == b, f"{path}: {a!r} != {b!r}"
