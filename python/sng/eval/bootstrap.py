"""Cluster bootstrap intervals for rates and means over evaluation samples.

Frames of one scene are strongly correlated (2 Hz frames of one drive through the same junction,
the same route, the same traffic), so resampling samples would treat 20 frames of one turn as 20
independent turns and give intervals far too narrow. The resampling unit is a cluster (the
benchmark's default: the scene, i.e. one drive on one map; `map` is the more conservative
choice): each replicate draws as many clusters as there are, with replacement, and takes every
sample of a drawn cluster as often as it was drawn (Davison & Hinkley 1997, section 3.8, "the
cluster bootstrap"; Field & Welsh 2007 for its consistency when clusters are independent).

Every statistic here is a ratio of sums over samples, sum(num) / sum(den): a rate over a subset
(num = 1 where the event happened, den = 1 where the sample belongs to the subset), a mean of a
per-sample value (den = 1), so a replicate is two dot products with the cluster counts. The
interval is the percentile interval of the replicates (replicates whose denominator is 0, where
no drawn cluster has a sample of the subset, are left out). Several model files of one recipe
(training seeds) are scored on the same samples; their statistic is the mean over seeds of each
file's ratio under the same cluster draw, so the interval covers the benchmark's sampling, not
the spread between seeds (reported beside it). Fewer than `min_clusters` clusters with data
give no interval. A paired difference between two planners uses the
same cluster draw for both, so the variation that both share (hard scenes) cancels.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class ClusterBootstrap:
    clusters: np.ndarray          # (N,) cluster label of each sample (any hashable values)
    resamples: int = 2000         # [-] bootstrap replicates
    confidence: float = 0.95      # [-] central interval
    seed: int = 0                 # [-] generator seed: same inputs, same interval
    min_clusters: int = 5         # [-] fewer clusters with data: no interval (NaN); a handful
    # of clusters cannot show the spread between them

    def __post_init__(self) -> None:
        labels = np.asarray(self.clusters)
        if labels.ndim != 1:
            raise ValueError(f"clusters: expected shape (N,), got {labels.shape}")
        if self.resamples < 1:
            raise ValueError(f"resamples must be >= 1, got {self.resamples}")
        if self.min_clusters < 2:
            raise ValueError(f"min_clusters must be >= 2, got {self.min_clusters}")
        if not 0.0 < self.confidence < 1.0:
            raise ValueError(f"confidence must be in (0, 1), got {self.confidence}")
        _, self.index = np.unique(labels, return_inverse=True)
        self.num_clusters = int(self.index.max()) + 1 if len(labels) else 0
        rng = np.random.default_rng(self.seed)
        c = self.num_clusters
        # (B, C) how often each cluster is drawn in each replicate
        self.counts = (rng.multinomial(c, np.full(c, 1.0 / c), size=self.resamples)
                       .astype(float) if c else np.zeros((self.resamples, 0)))

    def _sums(self, x: np.ndarray, name: str) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if x.shape != self.index.shape:
            raise ValueError(f"{name}: expected shape {self.index.shape}, got {x.shape}")
        if not np.all(np.isfinite(x)):
            raise ValueError(f"{name}: contains NaN or inf")
        return np.bincount(self.index, weights=x, minlength=self.num_clusters)

    def ratio_replicates(self, num: np.ndarray, den: np.ndarray) -> tuple[float, np.ndarray]:
        """(sum(num) / sum(den), (B,) replicates; NaN where a replicate's denominator is 0)."""
        n, d = self._sums(num, "num"), self._sums(den, "den")
        point = float(n.sum() / d.sum()) if d.sum() > 0 else float("nan")
        rn, rd = self.counts @ n, self.counts @ d
        with np.errstate(invalid="ignore", divide="ignore"):
            reps = np.where(rd > 0, rn / np.where(rd > 0, rd, 1.0), np.nan)
        return point, reps

    def interval(self, replicates: np.ndarray) -> tuple[float, float]:
        """Percentile interval of the finite replicates ((nan, nan) if there are none)."""
        reps = np.asarray(replicates, dtype=float)
        reps = reps[np.isfinite(reps)]
        if len(reps) == 0:
            return float("nan"), float("nan")
        a = (1.0 - self.confidence) / 2.0
        lo, hi = np.quantile(reps, [a, 1.0 - a])
        return float(lo), float(hi)

    def clusters_with(self, den: np.ndarray) -> int:
        """Clusters holding at least one sample with den > 0."""
        return int(np.count_nonzero(self._sums(den, "den") > 0))

    def estimate(self, parts: list[tuple[np.ndarray, np.ndarray]]) -> dict:
        """A ratio statistic of one planner, or of several seeds of one recipe (their mean):
        parts = [(num, den)] one per model file, all over the same N samples."""
        if not parts:
            raise ValueError("estimate: no (num, den) parts")
        points, reps = zip(*(self.ratio_replicates(n, d) for n, d in parts))
        value = float(np.mean(points))
        clusters = min(self.clusters_with(d) for _, d in parts)
        lo, hi = (self.interval(np.mean(np.stack(reps), axis=0))
                  if clusters >= self.min_clusters else (float("nan"), float("nan")))
        out = {"value": value, "ci": [lo, hi], "n": float(np.asarray(parts[0][1]).sum()),
               "clusters": clusters}
        if len(parts) > 1:
            out["per_seed"] = [float(p) for p in points]
            out["n_per_seed"] = [float(np.asarray(d).sum()) for _, d in parts]
            out["seed_sd"] = float(np.std(points, ddof=1))
        return out

    def difference(self, a: list[tuple[np.ndarray, np.ndarray]],
                   b: list[tuple[np.ndarray, np.ndarray]]) -> dict:
        """Paired difference (statistic of a) - (statistic of b) under the same draws."""
        pa, ra = zip(*(self.ratio_replicates(n, d) for n, d in a))
        pb, rb = zip(*(self.ratio_replicates(n, d) for n, d in b))
        diff = np.mean(np.stack(ra), axis=0) - np.mean(np.stack(rb), axis=0)
        clusters = min(self.clusters_with(d) for _, d in list(a) + list(b))
        lo, hi = (self.interval(diff) if clusters >= self.min_clusters
                  else (float("nan"), float("nan")))
        return {"difference": float(np.mean(pa) - np.mean(pb)), "ci": [lo, hi],
                "clusters": clusters, "excludes_zero": bool(lo > 0 or hi < 0)}
