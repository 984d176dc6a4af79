"""``sng-log summary``: channels, rates, gaps, planner status counts, who drove (model, guard,
brake, none: sng.runtime.messages.driver) and the latency from an ego state to the trajectory
planned from it, as a dict (JSON) and as text."""

from __future__ import annotations

from collections import Counter

import numpy as np

import sng
from sng.log.reader import Log
from sng.runtime import messages

STATUS_NAMES = {getattr(sng.trajectory_t, k): k[len("STATUS_"):]
                for k in dir(sng.trajectory_t) if k.startswith("STATUS_")}
HEALTH_NAMES = {getattr(sng.planner_status_t, k): k[len("HEALTH_"):]
                for k in dir(sng.planner_status_t) if k.startswith("HEALTH_")}
GAP_FACTOR = 1.5  # an interval above GAP_FACTOR x the channel's median interval is a gap


def _pct(values, qs=(50, 90, 99)) -> dict:
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        return {"count": 0}
    out = {"count": int(v.size)}
    out.update({f"p{q}": round(float(np.percentile(v, q)), 3) for q in qs})
    out["max"] = round(float(v.max()), 3)
    return out


def channel_stats(log: Log) -> dict:
    out = {}
    for name in sorted(log.channels):
        ch = log.channels[name]
        t = np.asarray(ch.times_us, dtype=np.int64)
        d = np.diff(t) * 1e-3 if len(t) > 1 else np.zeros(0)
        span_s = (t[-1] - t[0]) * 1e-6 if len(t) > 1 else 0.0
        med = float(np.median(d)) if d.size else 0.0
        gaps = d > GAP_FACTOR * med if d.size and med > 0 else np.zeros(0, bool)
        worst = np.argsort(d)[::-1][:3] if d.size else []
        out[name] = {
            "type": ch.type_name,
            "count": len(t),
            "rate_hz": round((len(t) - 1) / span_s, 3) if span_s > 0 else None,
            "first_s": round(log.rel_s(int(t[0])), 3) if len(t) else None,
            "last_s": round(log.rel_s(int(t[-1])), 3) if len(t) else None,
            "interval_ms": _pct(d) if d.size else {"count": 0},
            "gaps": int(gaps.sum()),
            "largest_gaps": [{"at_s": round(log.rel_s(int(t[i])), 3),
                              "ms": round(float(d[i]), 1)} for i in worst],
            "bytes_mean": round(float(np.mean(ch.sizes)), 1) if ch.sizes else 0,
            "bytes_max": max(ch.sizes) if ch.sizes else 0,
            "undecodable": ch.undecodable,
        }
    return out


def trajectory_stats(log: Log) -> dict:
    trajs = [m for _, m in log.messages.get("trajectory", [])]
    if not trajs:
        return {"count": 0}
    status = Counter(STATUS_NAMES.get(int(m.status), str(m.status)) for m in trajs)
    reasons = Counter(messages.reason_kind(m.reason) for m in trajs if m.reason)
    drivers = Counter(messages.driver(m) for m in trajs)
    return {"count": len(trajs), "valid": sum(bool(m.valid) for m in trajs),
            "status_counts": dict(status.most_common()),
            "driver_counts": {d: drivers.get(d, 0) for d in messages.DRIVERS},
            "driver_shares_pct": {d: round(100.0 * drivers.get(d, 0) / len(trajs), 2)
                                  for d in messages.DRIVERS},
            "reasons": dict(reasons.most_common(8))}


def status_stats(log: Log) -> dict:
    st = [m for _, m in log.messages.get("status", [])]
    if not st:
        return {"count": 0}
    health = Counter(HEALTH_NAMES.get(int(m.health), str(m.health)) for m in st)
    stages: dict[str, list[float]] = {}
    for m in st:
        for name, ms in zip(m.stage_names, m.stage_ms):
            stages.setdefault(name, []).append(ms)
    return {"count": len(st), "health_counts": dict(health.most_common()),
            "cycle_ms": _pct([m.cycle_ms for m in st]),
            "stage_ms_p50": {k: round(float(np.median(v)), 3) for k, v in stages.items()}}


def latency_stats(log: Log) -> dict:
    """[ms] log time of each trajectory minus the log time of the ego state it names
    (trajectory_t.ego_state_utime == ego_state_t.utime); both are the recorder's receive times."""
    ego_at: dict[int, int] = {}
    for t, m in log.messages.get("ego_state", []):
        ego_at.setdefault(int(m.utime), t)
    lat, unmatched = [], 0
    for t, m in log.messages.get("trajectory", []):
        if m.ego_state_utime == 0:
            continue
        t0 = ego_at.get(int(m.ego_state_utime))
        if t0 is None:
            unmatched += 1
        else:
            lat.append((t - t0) * 1e-3)
    out = _pct(lat)
    out["unmatched"] = unmatched
    return out


def summarize(log: Log) -> dict:
    return {"log": str(log.path), "duration_s": round(log.duration_s, 3),
            "events": sum(len(c.times_us) for c in log.channels.values()),
            "roles": log.role_channels, "channels": channel_stats(log),
            "trajectory": trajectory_stats(log), "planner_status": status_stats(log),
            "latency_ego_state_to_trajectory_ms": latency_stats(log)}


def format_text(s: dict) -> str:
    lines = [f"{s['log']}: {s['events']} events over {s['duration_s']:.1f} s"]
    lines.append(f"{'channel':<20}{'type':<24}{'count':>7}{'rate_hz':>9}{'max_gap_ms':>12}"
                 f"{'gaps':>6}{'bytes_max':>11}")
    for name, c in s["channels"].items():
        rate = f"{c['rate_hz']:.2f}" if c["rate_hz"] is not None else "-"
        gap = f"{c['interval_ms']['max']:.1f}" if c["interval_ms"]["count"] else "-"
        lines.append(f"{name:<20}{(c['type'] or '?'):<24}{c['count']:>7}{rate:>9}{gap:>12}"
                     f"{c['gaps']:>6}{c['bytes_max']:>11}")
    tr = s["trajectory"]
    if tr["count"]:
        lines.append(f"trajectories: {tr['count']}, valid {tr['valid']}; status "
                     + ", ".join(f"{k} {v}" for k, v in tr["status_counts"].items()))
        lines.append("who drove: " + ", ".join(
            f"{d} {tr['driver_counts'][d]} ({tr['driver_shares_pct'][d]:.1f} %)"
            for d in messages.DRIVERS))
    ps = s["planner_status"]
    if ps["count"]:
        c = ps["cycle_ms"]
        lines.append(f"planner cycle: p50 {c['p50']:.2f} ms, p99 {c['p99']:.2f} ms, max "
                     f"{c['max']:.2f} ms; health " + ", ".join(
                         f"{k} {v}" for k, v in ps["health_counts"].items()))
    lat = s["latency_ego_state_to_trajectory_ms"]
    if lat["count"]:
        lines.append(f"ego state -> trajectory: p50 {lat['p50']:.2f} ms, p99 {lat['p99']:.2f} ms,"
                     f" max {lat['max']:.2f} ms over {lat['count']} plans ({lat['unmatched']} "
                     "without their ego state in the log)")
    return "\n".join(lines)
