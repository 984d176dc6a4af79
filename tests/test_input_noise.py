"""sng.runtime.input_noise: levels, parsing, seeded draws, and what each kind of noise does."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sng import sample as S
from sng.runtime.input_noise import LEVELS, REALISTIC, InputNoise, NoisyInputs


def _objects(n: int) -> np.ndarray:
    arr = np.zeros((n, S.OBJECT_COLUMNS))
    arr[:, S.OBJ_X] = np.arange(n) * 10.0
    arr[:, S.OBJ_LENGTH], arr[:, S.OBJ_WIDTH] = 4.5, 1.9
    arr[:, S.OBJ_ID] = np.arange(n)
    return arr


@pytest.mark.parametrize("text,want", [
    ("none", InputNoise()),
    ("realistic", REALISTIC),
    ("realistic,drop_prob=0.2", InputNoise(**{**REALISTIC.as_dict(), "drop_prob": 0.2})),
    ("ego_xy_sigma_m=0.5, late_prob=1", InputNoise(ego_xy_sigma_m=0.5, late_prob=1.0)),
    ("", InputNoise()),
])
def test_parse(text, want):
    assert InputNoise.parse(text) == want


@pytest.mark.parametrize("text,msg", [
    ("loud", "unknown level 'loud'"),
    ("realistic,colour=1", "expected FIELD=VALUE"),
    ("drop_prob=", "expected FIELD=VALUE"),
    ("drop_prob=often", "drop_prob: expected a number"),
    ("drop_prob=1.5", "drop_prob must be in [0, 1]"),
    ("ego_xy_sigma_m=-1", "ego_xy_sigma_m must be a finite number >= 0"),
    ("ego_xy_sigma_m=nan", "ego_xy_sigma_m must be a finite number >= 0"),
    ("ego_correlation_s=0", "ego_correlation_s must be > 0"),
])
def test_parse_errors_name_the_field(text, msg):
    with pytest.raises(ValueError, match=msg.replace("[", r"\[").replace("]", r"\]")):
        InputNoise.parse(text)


def test_levels():
    assert not LEVELS["none"].active
    assert REALISTIC.active
    assert not InputNoise(ego_correlation_s=5.0).active  # a time constant alone adds nothing


def test_same_seed_same_noise_other_seed_other_noise():
    def draws(seed: int):
        n = NoisyInputs(REALISTIC, seed)
        poses = [n.ego(0.5 * k, np.zeros(3), 10.0) for k in range(20)]
        objs = [n.objects(_objects(30)) for _ in range(5)]
        return poses, objs, [n.dropped() for _ in range(50)]

    a, b, c = draws(3), draws(3), draws(4)
    assert all(np.array_equal(p[0], q[0]) and p[1] == q[1] for p, q in zip(a[0], b[0]))
    assert all(np.array_equal(x, y) for x, y in zip(a[1], b[1])) and a[2] == b[2]
    assert not np.array_equal(a[0][5][0], c[0][5][0])


def test_reset_restarts_the_sequence():
    n = NoisyInputs(REALISTIC, 1)
    first = [n.ego(0.5 * k, np.zeros(3), 0.0)[0] for k in range(5)]
    n.reset(1)
    again = [n.ego(0.5 * k, np.zeros(3), 0.0)[0] for k in range(5)]
    assert all(np.array_equal(p, q) for p, q in zip(first, again))


def test_pose_error_has_its_sigma_and_is_correlated():
    noise = InputNoise(ego_xy_sigma_m=0.2, ego_yaw_sigma_rad=0.01, ego_correlation_s=2.0)
    n = NoisyInputs(noise, 0)
    err = np.array([n.ego(0.5 * k, np.zeros(3), 0.0)[0] for k in range(20000)])
    assert np.std(err[:, 0]) == pytest.approx(0.2, rel=0.05)
    assert np.std(err[:, 2]) == pytest.approx(0.01, rel=0.05)
    lag1 = np.corrcoef(err[:-1, 0], err[1:, 0])[0, 1]
    assert lag1 == pytest.approx(math.exp(-0.5 / 2.0), abs=0.03)


def test_objects_missed_and_perturbed():
    arr = _objects(2000)
    out = NoisyInputs(InputNoise(object_miss_prob=0.1), 0).objects(arr)
    assert len(out) == pytest.approx(1800, abs=60)
    assert np.array_equal(out, arr[np.isin(arr[:, S.OBJ_ID], out[:, S.OBJ_ID])])  # no other change
    moved = NoisyInputs(InputNoise(object_xy_sigma_m=0.3, object_velocity_sigma_mps=0.5),
                        0).objects(arr)
    assert len(moved) == len(arr)
    assert np.std(moved[:, S.OBJ_X] - arr[:, S.OBJ_X]) == pytest.approx(0.3, rel=0.1)
    assert np.std(moved[:, S.OBJ_VY] - arr[:, S.OBJ_VY]) == pytest.approx(0.5, rel=0.1)
    assert np.array_equal(moved[:, S.OBJ_LENGTH], arr[:, S.OBJ_LENGTH])
    assert np.array_equal(moved[:, S.OBJ_ID], arr[:, S.OBJ_ID])
    assert len(NoisyInputs(REALISTIC, 0).objects(np.zeros((0, S.OBJECT_COLUMNS)))) == 0


def test_drop_and_late_rates():
    n = NoisyInputs(InputNoise(drop_prob=0.05, late_prob=0.1), 0)
    assert np.mean([n.dropped() for _ in range(20000)]) == pytest.approx(0.05, abs=0.01)
    assert np.mean([n.late() for _ in range(20000)]) == pytest.approx(0.1, abs=0.01)
    never = NoisyInputs(InputNoise(), 0)
    assert not any(never.dropped() or never.late() for _ in range(1000))
