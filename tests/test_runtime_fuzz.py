"""A small seeded fuzz of ``sng_planner --lcm`` (sng.runtime.fuzz): every category of hostile
message on every input channel, valid input at 10 Hz in between. The full run (>= 100,000
messages, the shipped model) is ``python/benchmarks/runtime_fuzz.py``."""

from __future__ import annotations

import struct
from pathlib import Path

import pytest
from runtime_helpers import save_reference_model

from sng.runtime import fuzz


@pytest.fixture(scope="module")
def model_file(tmp_path_factory) -> str:
    return str(save_reference_model(tmp_path_factory.mktemp("model") / "path_follower.pt"))


def test_attacks_are_seeded_and_cover_every_category_and_channel():
    a, b = fuzz.Attacks(5), fuzz.Attacks(5)
    first = [a.next() for _ in range(300)]
    assert first == [b.next() for _ in range(300)]
    assert {c for c, _, _ in first} == set(fuzz.CATEGORIES)
    assert {ch for _, ch, _ in first} == set(fuzz.CHANNELS)
    assert first != [fuzz.Attacks(6).next() for _ in range(300)]


def test_non_finite_fields_finds_nested_and_array_values():
    import sng

    m = sng.trajectory_t()
    m.num_poses, m.x, m.y, m.yaw, m.t = 2, [0.0, float("inf")], [0.0, 0.0], [0.0, 0.0], [1, 2]
    assert fuzz.non_finite_fields(m) == ["x"]
    m.origin_y = float("nan")
    assert fuzz.non_finite_fields(m) == ["origin_y", "x"]
    r = sng.route_t()
    mv = sng.maneuver_t()
    mv.s = float("-inf")
    r.maneuvers, r.num_maneuvers = [mv], 1
    assert fuzz.non_finite_fields(r) == ["maneuvers[0].s"]


def test_seeded_fuzz_meets_the_targets(model_file, lcm_url, tmp_path):
    proc = fuzz.start_node(Path(model_file), lcm_url, tmp_path / "stderr.txt", rate_hz=10)
    try:
        rep = fuzz.run(lcm_url, proc.pid, num_messages=1500, seed=13, burst=(1, 60),
                       warmup_s=1.5)
    finally:
        rep_rc = fuzz.stop_node(proc)
    rep.exit_code = rep_rc
    assert set(rep.per_category) == set(fuzz.CATEGORIES)
    assert rep.outputs.get("TRAJECTORY", 0) > 10
    assert rep.failures() == [], rep.as_dict()


@pytest.mark.parametrize("channel,count_at,valid,count", [
    ("TRAFFIC_LIGHTS", fuzz.LIGHTS_NUM, lambda v: v.traffic_lights(5), "num_lights"),
    ("ROUTE_LANES", fuzz.LANES_NUM, lambda v: v.route_lanes(5), "num_pieces")])
def test_the_optional_channels_get_every_attack_on_counts_and_values(channel, count_at, valid,
                                                                   count):
    a = fuzz.Attacks(3)
    seen = {}
    for _ in range(3000):
        cat, ch, data = a.next()
        if ch == channel:
            seen.setdefault(cat, []).append(data)
    assert {"bad_value", "bad_length", "length_attack", "truncated", "extended",
            "wrong_fingerprint", "random_bytes", "utime"} <= set(seen)
    assert getattr(valid(fuzz.ValidInput()), count) == 2
    # a length attack declares ~1e8..2e9 elements: what lcm-gen's decoder would allocate
    counts = [struct.unpack(">i", d[count_at:count_at + 4])[0] for d in seen["length_attack"]]
    assert min(counts) >= 10**8
