"""How much of the PDM score's comfort (C) the plan tracker makes or takes: the closed-loop
expert's replans (default suite, seed 0: the plans behind `closedloop`'s PDMS (replans)), their
C with the tracker's variants, and the C of the 10 Hz reference spline itself (the plan without
any tracking).

Rows: no lag (the tracker before the actuator lag), nuPlan's lag from zero and from the ego's
initial acceleration / steering without a preview, and, for comparison with the
scorer, the lagged tracker with its acceleration feed-forward taken 1-3 steps ahead (shifting the
reference array), and with acceleration and curvature taken 1-3 steps ahead
(TrackerConfig.feedforward_preview_steps: the scorer uses 2, the lag's delay of tau / dt).
C only, no other sub-metric: the rows differ in the tracker alone.

The replans are captured once from a closed-loop run of the world's expert (~1.5 min) and kept
in --cache for later runs.
C is NAVSIM's (sng.eval.pdm.comfort_signals: the states' applied accelerations and heading,
NAVSIM's filters); for the untracked spline its own acceleration and heading.
Run: PYTHONPATH=python .venv/bin/python python/analyses/tracker_comfort.py [--cache PATH]
     [--json docs/results/tracker_comfort.json]   (a record for python/benchmarks/results.py)
"""

from __future__ import annotations

import argparse
import pickle
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from sng.comfort import within_bounds
from sng.eval import closed_loop
from sng.eval.config import PdmConfig, TrackerConfig
from sng.eval.pdm import comfort_signals
from sng.eval.simulation import (
    Reference,
    SimulatedStates,
    initial_actuators,
    reference_from_plans,
    simulate,
)

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import results  # noqa: E402  (python/benchmarks/results.py: the record format)


def capture_replans(suite: str, seed: int, maps: Path) -> tuple[np.ndarray, np.ndarray]:
    """(ego_state (R, 4), plans (R, 8, 3)) of every replan of the expert on the suite."""
    routes = closed_loop.suite_replans(suite, closed_loop.WorldExpert(), maps, seed)
    scenes = [sc for sc_list, _ in routes.values() for sc in sc_list]
    plans = [p for _, p_list in routes.values() for p in p_list]
    return np.stack([sc.ego_state for sc in scenes]), np.stack(plans)


def ahead(a: np.ndarray, steps: int) -> np.ndarray:
    """a (B, N) shifted `steps` columns earlier, the last column repeated."""
    return np.concatenate([a[:, steps:], np.repeat(a[:, -1:], steps, 1)], 1) if steps else a


def comfort(states: SimulatedStates | Reference, ego_state: np.ndarray, cfg: PdmConfig) -> float:
    """C [%] of simulated states (NAVSIM's signals from their applied accelerations) or of the
    reference spline itself (its acceleration as the states', the first the ego's)."""
    if isinstance(states, Reference):
        shifted = np.concatenate([states.accel[:, 1:], states.accel[:, -1:]], 1)
        states = SimulatedStates(states.x, states.y, states.yaw, states.speed, shifted,
                                 np.zeros_like(shifted))
    sig = comfort_signals(states, ego_state, cfg.tracker.dt_s)
    return 100.0 * float(within_bounds(sig, cfg.comfort).mean())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--suite", default="default",
                        help="closed-loop suite whose expert replans are tracked (default default)")
    parser.add_argument("--seed", type=int, default=0, help="suite seed (default 0)")
    parser.add_argument("--maps", type=Path, default=Path("/tmp/tracker_comfort_maps"),
                        help="folder for the suite's generated maps (default %(default)s)")
    parser.add_argument("--cache", type=Path, default=Path("/tmp/tracker_comfort_replans.pkl"),
                        help="pickle of the captured replans, reused when it exists "
                             "(default %(default)s)")
    parser.add_argument("--json", type=Path, default=None,
                        help="write a results record here (python/benchmarks/results.py)")
    args = parser.parse_args()
    meta = results.start()
    if args.cache.exists():
        ego_state, plans = pickle.loads(args.cache.read_bytes())
    else:
        t0 = time.perf_counter()
        ego_state, plans = capture_replans(args.suite, args.seed, args.maps)
        args.cache.write_bytes(pickle.dumps((ego_state, plans)))
        print(f"captured {len(plans)} replans in {time.perf_counter() - t0:.0f} s -> {args.cache}")
    cfg = PdmConfig()
    ref = reference_from_plans(plans, ego_state[:, 0], cfg.tracker.dt_s, cfg.num_steps)
    no_lag = TrackerConfig(accel_time_constant_s=0.0, steering_time_constant_s=0.0,
                           feedforward_preview_steps=0)
    lag = TrackerConfig(feedforward_preview_steps=0)
    default = TrackerConfig()
    accel0, steer0 = initial_actuators(ego_state, cfg.ego)
    rows = [("reference spline, untracked (the plan itself)", comfort(ref, ego_state, cfg))]

    def tracked(name: str, tc: TrackerConfig, r: Reference, start: bool) -> None:
        init = (accel0, steer0) if start else (0.0, 0.0)
        rows.append((name, comfort(simulate(r, ego_state[:, 0], tc, cfg.ego, *init), ego_state,
                                   cfg)))

    tracked("no lag (former tracker)", no_lag, ref, True)
    tracked("lag, from zero accel / steering", lag, ref, False)
    tracked("lag, from the ego's accel / steering", lag, ref, True)
    for k in (1, 2, 3):
        tracked(f"lag + accel feed-forward {k} step(s) ahead", lag,
                replace(ref, accel=ahead(ref.accel, k)), True)
        tracked(f"lag + accel and curvature feed-forward {k} ahead"
                + (" (default)" if k == default.feedforward_preview_steps else ""),
                replace(lag, feedforward_preview_steps=k), ref, True)
    print(f"Expert replans, suite {args.suite}, seed {args.seed}: {len(plans)} plans")
    print(f"| {'tracker':<50} | {'C [%]':>6} |")
    print(f"|{'-' * 52}|{'-' * 8}|")
    for name, c in rows:
        print(f"| {name:<50} | {c:6.2f} |")
    if args.json:
        results.write_record(args.json, "tracker_comfort", {
            "suite": args.suite, "seed": args.seed, "plans": len(plans),
            "rows": [{"tracker": n, "c_pct": c} for n, c in rows]}, meta)


if __name__ == "__main__":
    main()
