"""Validation metrics, each its own small function. Trajectories (B, 8, 3) ego frame."""

from __future__ import annotations

import torch

WRONG_BRANCH_M = 3.0   # [m] a plan point this far from the route centerline left the route


def l2_per_step(pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """(B, 8, 3) x2 -> (B, 8) Euclidean position error [m] per future step."""
    return torch.linalg.norm(pred[..., :2] - target[..., :2], dim=-1)


def distance_to_polyline(points: torch.Tensor, polyline: torch.Tensor) -> torch.Tensor:
    """points (B, T, 2), polyline (B, R, 2) with R >= 2 -> (B, T) distance to the nearest
    segment [m]."""
    a, b = polyline[:, :-1], polyline[:, 1:]                      # (B, R-1, 2)
    ab = b - a
    ap = points[:, :, None] - a[:, None]                          # (B, T, R-1, 2)
    denom = (ab * ab).sum(-1).clamp_min(1e-9)[:, None]            # (B, 1, R-1)
    u = ((ap * ab[:, None]).sum(-1) / denom).clamp(0.0, 1.0)      # (B, T, R-1)
    closest = a[:, None] + u[..., None] * ab[:, None]
    return torch.linalg.norm(points[:, :, None] - closest, dim=-1).min(-1).values


def left_route(traj: torch.Tensor, route_ego: torch.Tensor,
               threshold_m: float = WRONG_BRANCH_M) -> torch.Tensor:
    """(B,) bool: some point of the trajectory lies more than threshold_m from the route."""
    return distance_to_polyline(traj[..., :2], route_ego).max(-1).values > threshold_m


def summarize(pred: torch.Tensor, batch: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """Per-sample quantities that validation sums: L2 at 1/2/3/4 s and mean, route leaving."""
    l2 = l2_per_step(pred, batch["future"])
    off = left_route(pred, batch["route_ego"])
    expert_off = left_route(batch["future"], batch["route_ego"])
    junction = batch["junction"].bool()
    return {"l2_mean": l2.mean(-1), "l2_1s": l2[:, 1], "l2_2s": l2[:, 3], "l2_3s": l2[:, 5],
            "l2_4s": l2[:, 7], "left_route": off.float(),
            "wrong_branch_junction": (off & junction).float(), "junction": junction.float(),
            "expert_left_route": expert_off.float()}


def finalize(sums: dict[str, float], count: int) -> dict[str, float]:
    """Sums of ``summarize`` over a split -> means; wrong-branch rate over junction samples."""
    out = {k: v / max(count, 1) for k, v in sums.items()
           if k not in ("wrong_branch_junction", "junction")}
    junctions = sums.get("junction", 0.0)
    out["junction_samples"] = junctions
    out["wrong_branch_rate"] = (sums["wrong_branch_junction"] / junctions) if junctions else 0.0
    out["samples"] = float(count)
    return out
