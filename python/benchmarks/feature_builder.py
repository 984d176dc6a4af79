"""Time per sample of the feature builder from Python (sng.features, C++), as training calls it.

A world-like sample: a 500 m route of 1,001 points with a turn and a roundabout, a 512 x 256
JPEG camera frame (quality 90, a rendered-looking gradient with noise), the tiny preset's inputs
(4 x 10 m path, 128 x 64 image with the reduced JPEG decode, 32 TBT tokens). Cases:

- ``build``: ``FeatureBuilder.build`` with the JPEG (SNG + ids + path + ego + image);
- ``build_no_image``: the same without the image (navigation only);
- ``build_noise``: with path noise (training);
- ``feature_transform``: ``FeatureTransform(sample)``: route construction + build + the target
  side (route window), returning torch tensors: what a DataLoader worker does per sample;
- ``decode_resize`` / ``normalize``: the two image stages alone;
- ``build_cached_rgb``: build from a uint8 (64, 128, 3) array (what a decode cache hands over).

Target: ``feature_transform`` <= 2 ms CPU per sample (the tiny model's training step costs
20-30 ms per sample on this machine, so the inputs are then < 10 % of it). Prints a table and
writes JSON (``--json``).

    PYTHONPATH=python .venv/bin/python python/benchmarks/feature_builder.py [--repeats 2000]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time
from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np
import torch

from sng import core, features
from sng.models import preset
from sng.sample import Sample
from sng.training.tbt_corpus import tokenizer_corpus

TARGET_MS = 2.0  # [ms] CPU per sample, feature_transform


def make_sample() -> Sample:
    s = np.linspace(0.0, 500.0, 1001)
    xy = np.column_stack([s, np.zeros_like(s)])
    xy[s > 200, 1] = 0.002 * (s[s > 200] - 200) ** 2      # a gentle left bend after 200 m
    maneuvers = np.array([[150.0, 3, 1, 0], [300.0, 8, 7, 2], [450.0, 4, 5, 0]])
    yy, xx = np.mgrid[0:256, 0:512]
    rng = np.random.default_rng(0)
    rgb = np.clip(np.stack([xx / 2, yy, (xx + yy) / 3], -1) + rng.normal(0, 10, (256, 512, 3)),
                  0, 255).astype(np.uint8)
    jpeg = cv2.imencode(".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR),
                        [cv2.IMWRITE_JPEG_QUALITY, 90])[1].tobytes()
    return Sample(scene_id="bench", map_name="m", t=0.0, image_front=jpeg, camera_front=np.eye(3),
                  camera_front_extrinsics=np.eye(4), ego_pose=np.array([120.0, 0.4, 0.02]),
                  ego_state=np.array([9.0, 0.3, 0.5, 0.1]), ego_history=np.zeros((5, 7)),
                  yaw_rate=0.0, route_xy=xy, maneuvers=maneuvers, command=1,
                  future=np.zeros((8, 3)), objects=np.zeros((0, 10)),
                  objects_future=np.zeros((0, 8, 3)), drivable_area=[], lanes=[], lane_ids=[],
                  traffic_lights=np.zeros((0, 3)), route_s=120.0, tags=["turn"])


def per_call(fn: Callable[[], object], repeats: int) -> tuple[float, float]:
    """(wall ms, CPU ms) per call, the best of 5 rounds of `repeats` calls."""
    best_wall, best_cpu = math.inf, math.inf
    for _ in range(5):
        w0, c0 = time.perf_counter(), time.process_time()
        for _ in range(repeats):
            fn()
        best_wall = min(best_wall, (time.perf_counter() - w0) / repeats)
        best_cpu = min(best_cpu, (time.process_time() - c0) / repeats)
    return best_wall * 1e3, best_cpu * 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2000,
                        help="calls per round, best of 5 rounds (default 2000)")
    parser.add_argument("--json", type=Path, default=None,
                        help="also write the times and the target check here")
    args = parser.parse_args()
    torch.set_num_threads(1)
    from sng.models.tokenizer import TbtTokenizer
    from sng.training.world_data import FeatureTransform

    cfg = preset("tiny")
    table = TbtTokenizer.train(tokenizer_corpus(seed=0), cfg.decoder.max_text_tokens).token_table()
    sample = make_sample()
    route = core.Route(sample.route_xy, sample.maneuvers)
    builder = features.FeatureBuilder.from_model_config(cfg, table)
    noisy = features.FeatureBuilder.from_model_config(cfg, table, path_noise=True)
    transform = FeatureTransform(cfg, table, path_noise=True)
    spec = features.image_spec(builder.metadata["image_preprocessing"])
    rgb = features.decode_resize(sample.image_front, spec)
    pose, state = sample.ego_pose, sample.ego_state
    cases = {
        "build": lambda: builder.build(route, pose, state, 120.0, sample.image_front),
        "build_no_image": lambda: builder.build(route, pose, state, 120.0),
        "build_noise": lambda: noisy.build(route, pose, state, 120.0, sample.image_front, 7),
        "build_cached_rgb": lambda: builder.build(route, pose, state, 120.0, rgb),
        "feature_transform": lambda: transform(sample),
        "decode_resize": lambda: features.decode_resize(sample.image_front, spec),
        "normalize": lambda: features.normalize(rgb, spec),
    }
    results = {}
    print(f"feature builder per sample, best of 5 x {args.repeats} calls, 1 thread, "
          f"load {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    print(f"{'case':<20} {'wall ms':>8} {'CPU ms':>8}")
    for name, fn in cases.items():
        wall, cpu = per_call(fn, args.repeats)
        results[name] = {"wall_ms": round(wall, 4), "cpu_ms": round(cpu, 4)}
        print(f"{name:<20} {wall:8.3f} {cpu:8.3f}")
    ok = results["feature_transform"]["cpu_ms"] <= TARGET_MS
    print(f"target feature_transform <= {TARGET_MS} ms CPU: {'met' if ok else 'NOT met'}")
    out = {"benchmark": "feature_builder", "repeats": args.repeats,
           "load_avg_1min": os.getloadavg()[0], "results": results,
           "target": {"case": "feature_transform", "cpu_ms_max": TARGET_MS, "met": ok}}
    if args.json:
        args.json.write_text(json.dumps(out, indent=1))
    print(json.dumps(out))


if __name__ == "__main__":
    main()
