"""C++ planner cycle vs a Python eager loop doing the same work; prints one table.

    .venv/bin/python python/benchmarks/runtime_latency.py [--arch sng_vla|path_follower]
                                     [--model FILE] [--iterations N] [--threads T]

C++: ``sng_planner --benchmark`` (its synthetic scene: 512x256 JPEG as the world's camera, 8
objects, a route with a left turn). Python, on the same kind of scene and per cycle: decode the four
LCM messages, SNG with the core bindings (route built once, as the node caches it), JPEG decode +
preprocessing (sng.models.preprocess), TBT ids (TableEncoder), the eager torch model, the collision
check on constant-velocity predictions (sng._collision), encode trajectory_t and sng_t. Without
--model, ``--arch sng_vla`` (default) builds the project's SNG-VLA tiny preset with random weights
(the shipped model's architecture), traces it for C++ as the export does and runs the eager module
in Python; ``--arch path_follower`` does the same with the reference path follower. A trained
TorchScript file given with --model runs as TorchScript from Python too (no eager weights in the
file), which flatters Python.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

import sng
from sng import _collision, core
from sng.eval import handmade
from sng.models.preprocess import decode_jpeg_rgb, preprocess_image
from sng.models.tokenizer import TableEncoder
from sng.runtime import messages, path_follower

REPO = sng.REPO_ROOT
STAGES = ["receive", "sng", "preprocess", "tokenize", "model", "collision", "publish"]


def cpp_table(model: Path, iterations: int, threads: int) -> dict[str, tuple[float, float]]:
    out = subprocess.run([str(sng.build_dir() / "bin" / "sng_planner"), "--benchmark", "--model",
                          str(model), "--iterations", str(iterations), "--threads", str(threads)],
                         capture_output=True, text=True, check=True).stdout
    table = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 6 and parts[1].isdigit():
            table[parts[0]] = (float(parts[2]), float(parts[4]))  # p50, p99
    return table


def scene_messages(utime: int) -> dict[str, bytes]:
    xy, man = handmade.left_turn(turn_x=150.0, radius_m=10.0)
    # the C++ synthetic scene's picture (synthetic_scene.cc), RGB here
    yy, xx = np.mgrid[0:256, 0:512]
    bgr = np.stack([xx * 255 // 512, yy * 255 // 256, (xx ^ yy) & 0xFF], axis=-1).astype(np.uint8)
    bgr[128:192, 170:340] = 40
    img = np.ascontiguousarray(bgr[..., ::-1])
    objs = np.concatenate([handmade.stopped_car(10.0 + 12 * i, 6.0 if i % 2 else -6.0, 100 + i)
                           for i in range(8)])
    return {"ego": messages.ego_state_msg(utime, 0.0, 0.0, 0.0, 10.0).encode(),
            "route": messages.route_msg(utime, 1, xy, man).encode(),
            "image": messages.image_msg(utime, rgb=img).encode(),
            "objects": messages.objects_msg(utime, objs).encode()}


def python_loop(model: torch.nn.Module, meta: dict, table: dict, iterations: int
                ) -> dict[str, list[float]]:
    params = core.SngParams()
    params.num_points, params.spacing_m = meta["path"]["num_points"], meta["path"]["spacing_m"]
    enc = TableEncoder(table)
    times: dict[str, list[float]] = {k: [] for k in STAGES + ["cycle"]}
    route = None
    for i in range(iterations + 10):
        msgs = scene_messages(1_000_000 + i * 100_000)
        t0 = time.perf_counter()
        ego = sng.ego_state_t.decode(msgs["ego"])
        rmsg = sng.route_t.decode(msgs["route"])
        image = sng.image_t.decode(msgs["image"])
        objs = sng.object_list_t.decode(msgs["objects"])
        if route is None:
            man = np.array([[m.s, m.action, m.hint, m.roundabout_exit] for m in rmsg.maneuvers])
            route = core.Route(np.stack([rmsg.x, rmsg.y], axis=1), man)
        t1 = time.perf_counter()
        s = core.ComputeSng(route, np.array([ego.x, ego.y, ego.yaw]), ego.vx, None, params)
        t2 = time.perf_counter()
        spec = meta["image_preprocessing"]
        img = torch.from_numpy(preprocess_image(decode_jpeg_rgb(image.data, spec), spec))[None]
        t3 = time.perf_counter()
        ids, mask = enc.encode(s.text)
        ids_t, mask_t = torch.tensor([ids]), torch.tensor([mask])
        path = torch.from_numpy(np.asarray(s.path.points, np.float32))[None]
        pmask = torch.from_numpy(np.asarray(s.path.mask, np.float32))[None]
        t4 = time.perf_counter()
        with torch.inference_mode():
            plan = model(ids_t, mask_t, path, pmask, torch.tensor([int(s.command)]), img,
                         torch.tensor([[ego.vx, ego.vy, ego.ax, ego.ay]], dtype=torch.float32))
        plan = plan[0].double().numpy()
        t5 = time.perf_counter()
        c, sn = math.cos(ego.yaw), math.sin(ego.yaw)
        ego_boxes, obj_boxes = [], [[] for _ in objs.objects]
        for k, (px, py, pyaw) in enumerate(plan):
            cx, cy = px + 1.45 * math.cos(pyaw), py + 1.45 * math.sin(pyaw)
            ego_boxes.append(_collision.Box2(x=ego.x + c * cx - sn * cy, y=ego.y + sn * cx + c * cy,
                                             yaw=ego.yaw + pyaw, length=5.3, width=2.4))
            for j, o in enumerate(objs.objects):
                t = 0.5 * (k + 1)
                obj_boxes[j].append(_collision.Box2(x=o.x + o.vx * t, y=o.y + o.vy * t, yaw=o.yaw,
                                                    length=o.length, width=o.width))
        _collision.FirstCollision(ego_boxes, obj_boxes)
        t6 = time.perf_counter()
        tr = sng.trajectory_t()
        tr.num_poses = len(plan)
        tr.x, tr.y, tr.yaw = plan[:, 0].tolist(), plan[:, 1].tolist(), plan[:, 2].tolist()
        tr.t = [0.5 * (k + 1) for k in range(len(plan))]
        tr.encode()
        sm = sng.sng_t()
        sm.text, sm.num_points = s.text, len(s.path.mask)
        sm.x, sm.y = path[0, :, 0].tolist(), path[0, :, 1].tolist()
        sm.mask = [int(v) for v in s.path.mask]
        sm.encode()
        t7 = time.perf_counter()
        if i >= 10:
            for name, a, b in zip(STAGES, [t0, t1, t2, t3, t4, t5, t6],
                                  [t1, t2, t3, t4, t5, t6, t7]):
                times[name].append((b - a) * 1e3)
            times["cycle"].append((t7 - t0) * 1e3)
    return times


def random_sng_vla(folder: Path) -> tuple[Path, torch.nn.Module, dict, dict]:
    """The tiny SNG-VLA with random weights, traced to `folder` as sng/training/export.py does."""
    import random

    from sng.features import preprocessing_spec
    from sng.models import INPUT_NAMES, build_model, input_spec, preset
    from sng.models.tokenizer import TbtTokenizer
    from sng.training.export import example_inputs

    rng = random.Random(0)
    actions = [a for a in core.Action.__members__.values() if a != core.Action.kUnknown]
    corpus = [core.TbtText(core.Tbt(current_action=rng.choice(actions),
                                    distance_m=rng.uniform(0, 500), time_s=rng.uniform(0, 60),
                                    next_action=rng.choice(actions), hint=core.Hint.kNone,
                                    exit_number=0)) for _ in range(500)]
    tok = TbtTokenizer.train(corpus, max_tokens=32)
    cfg = preset("tiny", decoder={"vocab_size": tok.vocab_size, "max_text_tokens": 32})
    torch.manual_seed(0)
    model = build_model(cfg).eval()
    meta = {"format_version": 1, "name": "sng_vla_tiny_random", "config": cfg.to_dict(),
            "input_spec": input_spec(cfg), "image_preprocessing": preprocessing_spec(cfg.vision),
            "path": {"num_points": cfg.num_path_points, "spacing_m": cfg.path_spacing_m}}
    table = tok.token_table()
    ex = example_inputs(cfg, 2, seed=0)
    with torch.no_grad():
        traced = torch.jit.trace(model, tuple(ex[k] for k in INPUT_NAMES), check_trace=False)
    file = folder / "sng_vla_tiny_random.pt"
    torch.jit.save(traced, str(file), _extra_files={"metadata.json": json.dumps(meta),
                                                     "token_table.json": json.dumps(table)})
    return file, model, meta, table


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--model", type=Path, default=None,
                    help="trained TorchScript file (default: --arch with random weights)")
    ap.add_argument("--arch", choices=["sng_vla", "path_follower"], default="sng_vla",
                    help="architecture built without --model (default %(default)s)")
    ap.add_argument("--iterations", type=int, default=200,
                    help="cycles timed per side (default %(default)s)")
    ap.add_argument("--threads", type=int, default=2,
                    help="libtorch threads, both sides (default %(default)s)")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    if args.model is None and args.arch == "path_follower":
        eager, meta, table = path_follower.build(image_width=128, image_height=64)
        tmp = Path(tempfile.mkdtemp()) / "path_follower.pt"
        torch.jit.save(torch.jit.script(eager), str(tmp),
                       _extra_files={"metadata.json": json.dumps(meta),
                                     "token_table.json": json.dumps(table)})
        model_file, model, kind = tmp, eager, "eager path follower, 128x64 input"
    elif args.model is None:
        model_file, model, meta, table = random_sng_vla(Path(tempfile.mkdtemp()))
        kind = "SNG-VLA tiny preset, random weights; Python runs it eager"
    else:
        extra = {"metadata.json": "", "token_table.json": ""}
        model = torch.jit.load(str(args.model), _extra_files=extra)
        meta, table = json.loads(extra["metadata.json"]), json.loads(extra["token_table.json"])
        model_file, kind = args.model, "TorchScript from Python"
    py = python_loop(model, meta, table, args.iterations)
    cpp = cpp_table(model_file, args.iterations, args.threads)
    print(f"model: {meta['name']} ({kind}), {args.threads} threads, {args.iterations} cycles")
    print(f"{'stage':<20}{'py_p50':>10}{'py_p99':>10}{'cpp_p50':>10}{'cpp_p99':>10}")
    for name in STAGES + ["cycle"]:
        p = np.percentile(py[name], [50, 99])
        c50, c99 = cpp.get(name, (float("nan"), float("nan")))
        print(f"{name:<20}{p[0]:>10.3f}{p[1]:>10.3f}{c50:>10.3f}{c99:>10.3f}")
    ratio = cpp["cycle"][0] / float(np.percentile(py["cycle"], 50))
    print(f"C++ cycle p50 / Python cycle p50 = {ratio:.2f} (target <= 0.5)")
    print(f"C++ everything except the model, p99 = {cpp['cycle_except_model'][1]:.3f} ms "
          "(target <= 2 ms)")


if __name__ == "__main__":
    main()
