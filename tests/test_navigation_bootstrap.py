"""Cluster bootstrap: intervals of known distributions, clustering widens them, paired
differences, several seeds, too few clusters, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from sng.eval.bootstrap import ClusterBootstrap


def test_bernoulli_interval_matches_the_normal_approximation() -> None:
    rng = np.random.default_rng(1)
    n, p = 2000, 0.3
    x = (rng.random(n) < p).astype(float)
    boot = ClusterBootstrap(np.arange(n), resamples=4000, seed=2)
    est = boot.estimate([(x, np.ones(n))])
    assert est["value"] == pytest.approx(x.mean())
    assert est["n"] == n and est["clusters"] == n
    half = 1.96 * np.sqrt(x.mean() * (1 - x.mean()) / n)        # 0.020
    lo, hi = est["ci"]
    assert (hi - lo) / 2 == pytest.approx(half, rel=0.1)
    assert lo < x.mean() < hi


def test_coverage_of_a_known_rate() -> None:
    """Over 200 independent data sets of 300 Bernoulli(0.2) samples, the 95 % interval holds
    the true rate in about 95 % of them."""
    rng = np.random.default_rng(3)
    hits = 0
    for k in range(200):
        x = (rng.random(300) < 0.2).astype(float)
        lo, hi = ClusterBootstrap(np.arange(300), resamples=400, seed=k).estimate(
            [(x, np.ones(300))])["ci"]
        hits += lo <= 0.2 <= hi
    assert 0.89 <= hits / 200 <= 0.99


def test_correlated_frames_widen_the_interval() -> None:
    """100 scenes of 20 identical frames: the cluster interval is about sqrt(20) times wider
    than one that treats the frames as independent."""
    rng = np.random.default_rng(4)
    per_scene = (rng.random(100) < 0.5).astype(float)
    x = np.repeat(per_scene, 20)
    scenes = np.repeat(np.arange(100), 20)
    one = np.ones(len(x))
    lo_c, hi_c = ClusterBootstrap(scenes, resamples=2000).estimate([(x, one)])["ci"]
    lo_s, hi_s = ClusterBootstrap(np.arange(len(x)), resamples=2000).estimate([(x, one)])["ci"]
    assert (hi_c - lo_c) / (hi_s - lo_s) == pytest.approx(np.sqrt(20), rel=0.2)


def test_rate_over_a_subset_and_empty_replicates() -> None:
    # wrong-branch style: rate over the decided samples only
    wrong = np.array([1, 0, 0, 0, 1, 0, 0, 0, 0, 0], float)
    decided = np.array([1, 1, 0, 0, 1, 1, 1, 0, 1, 1], float)
    boot = ClusterBootstrap(np.arange(10), resamples=500)
    est = boot.estimate([(wrong * decided, decided)])
    assert est["value"] == pytest.approx(2 / 7) and est["n"] == 7 and est["clusters"] == 7
    # a subset with no sample at all: undefined, no interval
    none = boot.estimate([(np.zeros(10), np.zeros(10))])
    assert np.isnan(none["value"]) and np.isnan(none["ci"][0]) and none["n"] == 0


def test_paired_difference() -> None:
    rng = np.random.default_rng(5)
    scenes = np.repeat(np.arange(60), 10)
    hard = np.repeat(rng.random(60), 10)            # shared scene difficulty
    a = (rng.random(600) < hard).astype(float)
    one = np.ones(600)
    boot = ClusterBootstrap(scenes, resamples=2000)
    same = boot.difference([(a, one)], [(a, one)])
    assert same["difference"] == 0.0 and same["ci"] == [0.0, 0.0] and not same["excludes_zero"]
    b = np.maximum(a, (rng.random(600) < 0.3).astype(float))   # b fails more often than a
    d = boot.difference([(a, one)], [(b, one)])
    assert d["difference"] == pytest.approx(a.mean() - b.mean())
    assert d["ci"][1] < 0 and d["excludes_zero"]
    # pairing: the interval on the difference is narrower than either planner's own
    wa = np.diff(boot.estimate([(a, one)])["ci"])[0]
    assert np.diff(d["ci"])[0] < wa


def test_seeds_of_one_recipe() -> None:
    scenes = np.repeat(np.arange(20), 5)
    one = np.ones(100)
    s1, s2 = np.zeros(100), np.ones(100)
    est = ClusterBootstrap(scenes, resamples=200).estimate([(s1, one), (s2, one)])
    assert est["value"] == 0.5 and est["per_seed"] == [0.0, 1.0]
    assert est["seed_sd"] == pytest.approx(np.std([0, 1], ddof=1))
    assert est["ci"] == [0.5, 0.5]            # the data do not vary, only the seeds


def test_too_few_clusters_give_no_interval() -> None:
    x = np.array([0, 1, 0, 1], float)
    est = ClusterBootstrap(np.array(["a", "a", "b", "b"]), resamples=100).estimate(
        [(x, np.ones(4))])
    assert est["value"] == 0.5 and est["clusters"] == 2 and np.isnan(est["ci"][0])


@pytest.mark.parametrize("kwargs,match", [
    ({"clusters": np.zeros((2, 2))}, "clusters: expected shape"),
    ({"clusters": np.arange(3), "resamples": 0}, "resamples must be >= 1"),
    ({"clusters": np.arange(3), "confidence": 1.0}, "confidence must be in"),
    ({"clusters": np.arange(3), "min_clusters": 1}, "min_clusters must be >= 2"),
])
def test_bad_configuration(kwargs, match) -> None:
    with pytest.raises(ValueError, match=match):
        ClusterBootstrap(**kwargs)


def test_bad_values() -> None:
    boot = ClusterBootstrap(np.arange(3))
    with pytest.raises(ValueError, match="num: expected shape"):
        boot.estimate([(np.zeros(2), np.ones(3))])
    with pytest.raises(ValueError, match="den: contains NaN"):
        boot.estimate([(np.zeros(3), np.array([1.0, np.nan, 1.0]))])
    with pytest.raises(ValueError, match="no .num, den. parts"):
        boot.estimate([])
