"""A table cell: the mean over training seeds, with a 95 % interval from a two-level bootstrap.

Every statistic is a ratio of sums over samples (or routes), sum(num) / sum(den), as in
sng.eval.bootstrap. One replicate draws the evaluation's clusters with replacement (scenes of the
open-loop split and of the junction benchmark, routes of the closed loop: sng.eval.bootstrap's
ClusterBootstrap, the same draws for every planner of a source) and, independently, the
training seeds with replacement; its value is the mean over the drawn seeds of each seed's ratio
under the cluster draw. The percentile interval of the replicates therefore covers both the
benchmark's sampling and the spread between training seeds (with one seed, the cluster bootstrap
alone). Paired differences of two rows use the same cluster and seed draws (seed i of one row
with seed i of the other: the same training seed).
"""

from __future__ import annotations

import warnings

import numpy as np

from sng.eval.bootstrap import ClusterBootstrap

Parts = list[tuple[np.ndarray, np.ndarray]]   # one (num, den) per seed, over the same samples


class SeedClusterBootstrap:
    def __init__(self, clusters: np.ndarray, resamples: int = 2000, confidence: float = 0.95,
                 seed: int = 0, min_clusters: int = 5) -> None:
        self.boot = ClusterBootstrap(np.asarray(clusters), resamples, confidence, seed,
                                     min_clusters)
        self.resamples = resamples
        self.seed = seed
        self._draws: dict[int, np.ndarray] = {}

    def seed_draws(self, k: int) -> np.ndarray:
        """(B, k) training-seed indices per replicate (the same for every row with k seeds)."""
        if k not in self._draws:
            rng = np.random.default_rng([self.seed, k])
            self._draws[k] = rng.integers(0, k, size=(self.resamples, k))
        return self._draws[k]

    def replicates(self, parts: Parts) -> tuple[list[float], np.ndarray, int]:
        """(point per seed, (B,) replicates of the seed mean, clusters with data)."""
        if not parts:
            raise ValueError("replicates: no (num, den) parts")
        points, reps = zip(*(self.boot.ratio_replicates(n, d) for n, d in parts))
        reps = np.stack(reps)                                        # (S, B)
        if len(parts) > 1:
            draws = self.seed_draws(len(parts))                      # (B, S)
            with warnings.catch_warnings():    # a replicate where no drawn seed has data: NaN
                warnings.simplefilter("ignore", RuntimeWarning)
                rep = np.nanmean(reps[draws, np.arange(self.resamples)[:, None]], axis=1)
        else:
            rep = reps[0]
        clusters = min(self.boot.clusters_with(d) for _, d in parts)
        return [float(p) for p in points], rep, clusters

    def _interval(self, rep: np.ndarray, clusters: int) -> list[float]:
        if clusters < self.boot.min_clusters:
            return [float("nan"), float("nan")]
        return list(self.boot.interval(rep))

    def estimate(self, parts: Parts) -> dict:
        points, rep, clusters = self.replicates(parts)
        finite = [p for p in points if np.isfinite(p)]
        out = {"value": float(np.mean(finite)) if finite else float("nan"),
               "ci": self._interval(rep, clusters),
               "n": float(np.asarray(parts[0][1]).sum()), "clusters": clusters,
               "seeds": len(parts), "per_seed": points}
        if len(finite) > 1:
            out["seed_sd"] = float(np.std(finite, ddof=1))
        return out

    def mean_of(self, stats: list[Parts]) -> dict:
        """The mean of several statistics (e.g. Multi-Ability over its families), each replicate
        the mean of those statistics that have data in it."""
        reps, points, clusters = [], [], []
        for parts in stats:
            p, r, c = self.replicates(parts)
            points.append(p)
            reps.append(r)
            clusters.append(c)
        with warnings.catch_warnings():        # statistics without data in a replicate
            warnings.simplefilter("ignore", RuntimeWarning)
            per_seed = np.nanmean(np.array(points, float), axis=0)       # (S,)
            rep = np.nanmean(np.stack(reps), axis=0)
        present = [c for c in clusters if c > 0]
        value = float(np.nanmean(per_seed)) if np.isfinite(per_seed).any() else float("nan")
        return {"value": value, "ci": self._interval(rep, max(present, default=0)),
                "n": float(len(present)), "clusters": max(present, default=0),
                "seeds": len(per_seed), "per_seed": [float(v) for v in per_seed]}

    def difference(self, a: Parts, b: Parts) -> dict:
        """(statistic of a) - (statistic of b), same cluster and seed draws; a and b must have
        as many seeds (seed i paired with seed i)."""
        if len(a) != len(b):
            raise ValueError(f"difference: {len(a)} seeds vs {len(b)}; pairs need equal counts")
        pa, ra, ca = self.replicates(a)
        pb, rb, cb = self.replicates(b)
        ci = self._interval(ra - rb, min(ca, cb))
        d = float(np.mean(pa) - np.mean(pb))
        return {"difference": d, "ci": ci, "clusters": min(ca, cb),
                "excludes_zero": bool(np.isfinite(ci[0]) and (ci[0] > 0 or ci[1] < 0))}
