"""Soak: ``sng_planner --lcm`` at 10 Hz for a while; rate held and resident-memory growth.

    .venv/bin/python python/benchmarks/runtime_soak.py --minutes 10 [--model FILE] [--json OUT]

The issue's target is 10 Hz held for 10 minutes with resident memory growing by less than 5 MB.
A publisher sends a full scene (ego state, route, 512x256 JPEG on both front cameras, 8 objects)
at 20 Hz; the script samples the planner's VmRSS from /proc every 5 s, counts the trajectories
it publishes, and prints a table. Growth is measured from the first sample after `--warmup-s`
(allocator and libtorch warm-up) to the last. The default (0.5 min) is what scripts/bench.sh
runs. ``--json`` writes the measured numbers (rate, gaps, windows, RSS growth, exit code) to a
file.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import lcm
import numpy as np

import sng
from sng import bus
from sng.eval import handmade
from sng.runtime import messages, path_follower


def rss_kib(pid: int) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise RuntimeError(f"no VmRSS for pid {pid}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--minutes", type=float, default=0.5,
                    help="[min] soak duration (default %(default)s)")
    ap.add_argument("--model", type=Path, default=None,
                    help="TorchScript model (default: the reference path follower, exported)")
    ap.add_argument("--warmup-s", type=float, default=20.0,
                    help="[s] before the memory growth baseline sample (default %(default)s)")
    ap.add_argument("--threads", type=int, default=1, help="libtorch threads (node default 1)")
    ap.add_argument("--json", type=Path, default=None, help="write the numbers here")
    args = ap.parse_args()
    bus.ensure_multicast_route()
    url = bus.test_url(30000 + os.getpid() % 5000)
    tmp = Path(tempfile.mkdtemp())
    model = args.model or tmp / "path_follower.pt"
    if args.model is None:
        path_follower.save(model, image_width=224, image_height=224)
    cfg = tmp / "soak.cfg"
    cfg.write_text(f"lcm_url = {url}\nrate_hz = 10\nnum_threads = {args.threads}\n")
    proc = subprocess.Popen([str(sng.build_dir() / "bin" / "sng_planner"), "--lcm", "--config",
                             str(cfg), "--model", str(model)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    if "ready" not in proc.stdout.readline():
        print(proc.stderr.read(), file=sys.stderr)
        return 1
    stop = threading.Event()
    xy, man = handmade.left_turn(turn_x=150.0, radius_m=10.0)
    route = messages.route_msg(1, 1, xy, man).encode()
    image = messages.image_msg(0, rgb=handmade.synthetic_camera_image(512, 256))
    # the narrow front camera too: a model that reads it (the shipped one) plans only with it
    narrow = messages.image_msg(0, jpeg=image.data, camera_name="front_narrow")
    objs = np.concatenate([handmade.stopped_car(10.0 + 12 * i, 6.0 if i % 2 else -6.0, 100 + i)
                           for i in range(8)])

    def publish() -> None:
        lc = lcm.LCM(url)
        k = 0
        while not stop.is_set():
            u = 1_000_000 + k * 50_000
            image.utime = u
            lc.publish("ROUTE", route)
            lc.publish("OBJECTS", messages.objects_msg(u, objs).encode())
            lc.publish("CAMERA_FRONT", image.encode())
            narrow.utime = u
            lc.publish("CAMERA_FRONT_NARROW", narrow.encode())
            lc.publish("EGO_STATE", messages.ego_state_msg(u, 0.0, 0.0, 0.0, 10.0).encode())
            k += 1
            time.sleep(0.05)

    counts = {"all": 0, "ok": 0}
    lc = lcm.LCM(url)

    arrivals: list[float] = []

    def on_traj(_c: str, data: bytes) -> None:
        arrivals.append(time.monotonic())
        counts["all"] += 1
        counts["ok"] += sng.trajectory_t.decode(data).status == sng.trajectory_t.STATUS_OK

    lc.subscribe("TRAJECTORY", on_traj)
    threading.Thread(target=publish, daemon=True).start()
    start = time.monotonic()
    samples: list[tuple[float, int, int]] = []
    next_sample = start
    while time.monotonic() - start < args.minutes * 60:
        lc.handle_timeout(50)
        if time.monotonic() >= next_sample:
            samples.append((time.monotonic() - start, rss_kib(proc.pid), counts["all"]))
            next_sample += 5.0
    samples.append((time.monotonic() - start, rss_kib(proc.pid), counts["all"]))
    stop.set()
    proc.terminate()
    rc = proc.wait(10)
    after = [s for s in samples if s[0] >= min(args.warmup_s, samples[-1][0] / 2)]
    t0, rss0, n0 = after[0]
    t1, rss1, n1 = samples[-1]
    print(f"sng_planner soak: {args.minutes:.1f} min, model {model.name}, {args.threads} threads")
    print(f"{'t_s':>8}{'rss_mib':>10}{'trajectories':>14}")
    for t, rss, n in samples[:: max(1, len(samples) // 12)]:
        print(f"{t:>8.0f}{rss / 1024:>10.1f}{n:>14}")
    print(f"rate {((n1 - n0) / (t1 - t0)):.2f} Hz over [{t0:.0f}, {t1:.0f}] s (target 10); "
          f"{counts['ok']}/{counts['all']} OK")
    late = [a for a in arrivals if a - start >= t0]
    gaps = np.diff(late) * 1e3 if len(late) > 1 else np.array([float("nan")])
    windows = np.histogram(late, bins=np.arange(start + t0, start + t1 + 1e-9, 5.0))[0] / 5.0
    print(f"gap between trajectories: p50 {np.percentile(gaps, 50):.1f} ms, p99 "
          f"{np.percentile(gaps, 99):.1f} ms, max {gaps.max():.1f} ms; 5 s windows at >= 9.5 Hz: "
          f"{int((windows >= 9.5).sum())}/{len(windows)} (slowest {windows.min():.1f} Hz)")
    print(f"RSS growth {(rss1 - rss0) / 1024:.2f} MiB over [{t0:.0f}, {t1:.0f}] s (target < 5 MB)"
          f"; exit code {rc}")
    if args.json:
        rate = (n1 - n0) / (t1 - t0)
        out = {"minutes": args.minutes, "model": str(model), "threads": args.threads,
               "window_s": [round(t0, 1), round(t1, 1)], "rate_hz": round(rate, 3),
               "trajectories": counts["all"], "ok": counts["ok"],
               "gap_ms": {"p50": round(float(np.percentile(gaps, 50)), 1),
                          "p99": round(float(np.percentile(gaps, 99)), 1),
                          "max": round(float(gaps.max()), 1)},
               "windows_at_9_5_hz": [int((windows >= 9.5).sum()), len(windows)],
               "slowest_window_hz": round(float(windows.min()), 2) if len(windows) else None,
               "rss_start_mib": round(rss0 / 1024, 2),
               "rss_growth_mib": round((rss1 - rss0) / 1024, 3),
               "exit_code": rc, "targets_met": bool(rc == 0 and rate >= 9.9 and
                                                    (rss1 - rss0) / 1024 < 5.0)}
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(out, indent=2) + "\n")
    return 0 if rc == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
