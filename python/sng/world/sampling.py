"""Which moments of a scene become samples: maneuver tags, situations, balanced steps, recovery.

A scene's 10 Hz log holds far more lane following than junctions. The junction recipe
(``Sampling``) turns any 10 Hz step into a sample, at a rate that depends on what the step is
about: the maneuver tag (``MANEUVER_TAGS``: the route's next maneuver while it is within reach,
else lane following) and the situation (a red light ahead, a queue, a yield at a roundabout
entry, an early lane change). It also adds **recovery samples**: the ego displaced laterally and
in heading from the expert's pose, the future the expert's way back to the centerline
(``expert.Recovery``), checked for comfort, the drivable area and collisions.

Pure functions over a ``RoutePlan`` and the scene's log; no simulation here.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass

import numpy as np

from sng import collision
from sng.enums import Action, Hint
from sng.sample import MANEUVER_TAGS
from sng.world import checks
from sng.world.expert import ExpertDriver, Recovery
from sng.world.network import RoadNetwork
from sng.world.routing import RoutePlan
from sng.world.sim import STEP_S

APPROACH_M = 60.0             # [m] a maneuver this close ahead (rear axle) is within reach
ACTIVE_MARGIN_M = 5.0         # [m] active: the expert's 4 s future gets this close to its start
RED_LIGHT_RANGE_M = 60.0      # [m] a red / yellow route light this far ahead: red_light
QUEUE_GAP_M = 30.0            # [m] a vehicle ahead in the corridor closer than this ...
QUEUE_SPEED_MPS = 3.0         # [m/s] ... and slower than this: queue
FREE_FLOW_FRACTION = 0.85     # [-] speed at least this fraction of the lane's limit ...
FREE_FLOW_HEADWAY_S = 3.0     # [s] ... and no vehicle ahead within this time gap: free_flow
STANDING_MPS = 0.5            # [m/s] the ego counts as standing below this speed ...
STANDING_TRAVEL_M = 1.0       # [m] ... when it also moves less than this in its 4 s future
HIGHWAY_HINTS = (Hint.ENTER_HIGHWAY, Hint.EXIT_HIGHWAY, Hint.ENTER_RAMP, Hint.MERGE)
SITUATION_TAGS = ("red_light", "queue", "roundabout_yield", "early_lane_change")

# recovery: what the way back may ask of the ego (comfortable, inside the world's tracker)
RECOVERY_MIN_SPEED_MPS = 1.0  # [m/s] slower egos get no recovery sample (nothing to steer with)
RECOVERY_MIN_TRAVEL_M = 8.0   # [m] the expert must drive this far in the 4 s future
RECOVERY_TIME_S = 2.5         # [s] shortest return, as distance at the current speed ...
RECOVERY_MIN_LENGTH_M = 10.0  # [m] ... and at least this long
RECOVERY_MAX_TIME_S = 6.0     # [s] longest return tried (then smaller displacements)
RECOVERY_MAX_LAT_ACCEL = 2.5  # [m/s^2] lateral acceleration of the way back (route included)
RECOVERY_MAX_YAW_RATE = 0.8   # [rad/s] (comfort bound 0.95, sng.comfort)
RECOVERY_MAX_EXTRA_CURVATURE = 0.05  # [1/m] curvature added to the route's (tracker: 0.2 1/m)
RECOVERY_TRIES = 3            # displacement halved after each failed try


@dataclass(frozen=True)
class Sampling:
    """The junction recipe: how often each kind of step becomes a sample, and recovery samples.

    Periods are multiples of the 0.1 s step. A step is a sample when its step index is a
    multiple of the shortest period that applies to it (maneuver, situation; an ego that
    stands and keeps standing for 4 s only every ``standing_period_s``; one about to start
    moving counts as moving). A maneuver is *active* while the expert's
    4 s future reaches into it (until its end), *approached* while it is within APPROACH_M."""
    turn_period_s: float = 0.3       # [s] an active turn_left or turn_right
    roundabout_period_s: float = 0.5  # [s] an active roundabout (entry wait and ring: long)
    junction_period_s: float = 0.3   # [s] an active straight_junction, keep_lane or highway
    approach_period_s: float = 0.5   # [s] a maneuver approached, not yet active
    follow_period_s: float = 1.0     # [s] lane_follow
    situation_period_s: float = 0.5  # [s] red light / queue / roundabout yield / lane change
    free_flow_period_s: float = 0.5  # [s] free flow at the lane's limit
    standing_period_s: float = 1.0   # [s] the ego standing for the next 4 s, whatever else
    recovery_fraction: float = 0.3   # [-] share of sample steps that also give a recovery sample
    recovery_lateral_m: tuple[float, float] = (0.2, 1.2)  # [m] |lateral displacement| range
    recovery_heading_rad: float = 0.12  # [rad] heading displacement drawn in +- this
    route_candidates: int = 3        # [-] random routes drawn per scene; the most maneuvers wins
    tail_m: float = 50.0             # [m] the scene ends this far past the end of the route's
                                     # last maneuver (and 4 s later, for the future)

    def __post_init__(self) -> None:
        for name in ("turn_period_s", "roundabout_period_s", "junction_period_s",
                     "approach_period_s", "follow_period_s", "situation_period_s",
                     "free_flow_period_s", "standing_period_s"):
            v = getattr(self, name)
            steps = v / STEP_S
            if not (math.isfinite(v) and 1 <= round(steps) <= 100
                    and abs(steps - round(steps)) < 1e-6):
                raise ValueError(f"Sampling.{name}: must be a multiple of {STEP_S} s in "
                                 f"[0.1, 10] s, got {v}")
        if not 0.0 <= self.recovery_fraction <= 1.0:
            raise ValueError(f"Sampling.recovery_fraction: must be in [0, 1], got "
                             f"{self.recovery_fraction}")
        lo, hi = self.recovery_lateral_m
        if not 0.0 <= lo <= hi <= 3.0:
            raise ValueError(f"Sampling.recovery_lateral_m: need 0 <= lo <= hi <= 3 m, got "
                             f"{self.recovery_lateral_m}")
        if not 0.0 <= self.recovery_heading_rad <= 0.5:
            raise ValueError(f"Sampling.recovery_heading_rad: must be in [0, 0.5], got "
                             f"{self.recovery_heading_rad}")
        if self.route_candidates < 1:
            raise ValueError(f"Sampling.route_candidates: must be >= 1, got "
                             f"{self.route_candidates}")
        if not (math.isfinite(self.tail_m) and self.tail_m >= 0):
            raise ValueError(f"Sampling.tail_m: must be finite and >= 0, got {self.tail_m}")

    def steps(self, period_s: float) -> int:
        return round(period_s / STEP_S)


# The benchmark's sampling: the same steps, sparser (evaluation needs scenes, not near
# duplicates), and no recovery samples (the expert's own driving is the reference)
BENCHMARK_SAMPLING = Sampling(turn_period_s=0.5, roundabout_period_s=0.5,
                              junction_period_s=0.5, approach_period_s=1.0,
                              follow_period_s=2.0, situation_period_s=1.0,
                              free_flow_period_s=2.0, standing_period_s=2.0,
                              recovery_fraction=0.0)


def maneuver_tag(action: int, hint: int) -> str:
    """The ``MANEUVER_TAGS`` entry of a route maneuver (maneuver_t action and hint)."""
    if action in (Action.TURN_LEFT, Action.U_TURN):
        return "turn_left"
    if action == Action.TURN_RIGHT:
        return "turn_right"
    if action == Action.ENTER_ROUNDABOUT:
        return "roundabout"
    if hint in HIGHWAY_HINTS and action in (Action.NONE, Action.STRAIGHT, Action.KEEP_LEFT,
                                            Action.KEEP_RIGHT):
        return "highway"
    if action in (Action.KEEP_LEFT, Action.KEEP_RIGHT):
        return "keep_lane"
    if action == Action.STRAIGHT:
        return "straight_junction"
    return "lane_follow"



# Scene families a route can be chosen for (``SceneSpec.families``, sng-world generate
# --families): motorway (at least MOTORWAY_SHARE of its length on highway edges,
# ``RoadNetwork.is_highway``), junction (a turn or a straight crossing at a junction that is not a
# roundabout, where three or more roads meet), roundabout (it enters a roundabout).
SCENE_FAMILIES = ("motorway", "junction", "roundabout")
MOTORWAY_SHARE = 0.5  # [-] share of a route's edge length on highway edges for "motorway"
JUNCTION_TAGS = ("turn_left", "turn_right", "straight_junction")


def check_families(families, field: str = "families") -> tuple[str, ...] | None:
    """``families`` (an iterable of SCENE_FAMILIES names, or None: any route) as a tuple;
    an unknown or empty list is an error naming ``field``."""
    if families is None:
        return None
    fams = tuple(families)
    unknown = [f for f in fams if f not in SCENE_FAMILIES]
    if unknown or not fams:
        raise ValueError(f"{field}: unknown scene families {unknown or fams!r}; known: "
                         f"{', '.join(SCENE_FAMILIES)}")
    return fams


def motorway_share(plan: RoutePlan, rn: RoadNetwork) -> float:
    """[-] share of the route's length on its edges (junction internal lanes left out) that
    lies on highway edges."""
    total = highway = 0.0
    for s0, s1, lid in plan.lane_at:
        if lid.startswith(":"):
            continue
        total += s1 - s0
        if rn.is_highway(lid.rsplit("_", 1)[0]):
            highway += s1 - s0
    return highway / total if total > 0 else 0.0


def scene_families(plan: RoutePlan, rn: RoadNetwork) -> set[str]:
    """The SCENE_FAMILIES a route belongs to (none, one or several)."""
    out = set()
    if motorway_share(plan, rn) >= MOTORWAY_SHARE:
        out.add("motorway")
    acts = [int(m[1]) for m in plan.maneuvers]
    if Action.ENTER_ROUNDABOUT in acts or plan.roundabout_entries:
        out.add("roundabout")
    if any(maneuver_tag(int(m[1]), int(m[2])) in JUNCTION_TAGS
           and _roads_at(plan, rn, float(m[0])) >= 3 for m in plan.maneuvers):
        out.add("junction")
    return out


def _roads_at(plan: RoutePlan, rn: RoadNetwork, s: float) -> int:
    """Roads meeting at the junction of the route's maneuver at arc length s: the nodes its
    edges lead to or come from (2 where a road only changes its lanes: no junction; 0 when no
    junction internal lane follows s)."""
    for _s0, s1, lid in plan.lane_at:
        if s1 > s - 1e-6 and lid.startswith(":"):
            node_id = lid[1:].rsplit("_", 2)[0]
            if not rn.net.hasNode(node_id):
                return 0
            node = rn.net.getNode(node_id)
            return len({e.getFromNode().getID() for e in node.getIncoming()
                        if not e.getID().startswith(":")}
                       | {e.getToNode().getID() for e in node.getOutgoing()
                          if not e.getID().startswith(":")})
    return 0


@dataclass(frozen=True)
class ManeuverSpan:
    """One route maneuver and the arc lengths it spans (rear axle, m)."""
    start_s: float        # the maneuver's s (its junction's first internal lane)
    end_s: float          # where its junction's internal lanes end (roundabout: the ring exit)
    tag: str              # MANEUVER_TAGS entry
    row: np.ndarray       # (4,) s, action, hint, exit (sample.MAN_* columns)


def maneuver_spans(plan: RoutePlan, rn: RoadNetwork) -> list[ManeuverSpan]:
    """The spans of ``plan``'s maneuvers in driving order."""
    out = []
    for row in plan.maneuvers:
        s_m = float(row[0])
        ring = rn.roundabout_edges if int(row[1]) == Action.ENTER_ROUNDABOUT else set()
        end = s_m
        for _s0, s1, lid in plan.lane_at:
            if s1 <= s_m + 1e-6:
                continue
            if not (lid.startswith(":") or lid.rsplit("_", 1)[0] in ring):
                break
            end = s1
        out.append(ManeuverSpan(s_m, end, maneuver_tag(int(row[1]), int(row[2])),
                                np.asarray(row, dtype=np.float64).copy()))
    return out


def next_maneuver(spans: list[ManeuverSpan], s: float, s_future: float
                  ) -> tuple[str, ManeuverSpan | None, bool]:
    """(maneuver tag, next span, active) at arc length s, the expert reaching s_future in 4 s:
    the first span not yet left behind; its tag while it is within reach (active: the 4 s
    future reaches within ACTIVE_MARGIN_M of its start; or APPROACH_M ahead), else
    "lane_follow" (also when no maneuver is left)."""
    for sp in spans:
        if sp.end_s >= s:
            active = s_future >= sp.start_s - ACTIVE_MARGIN_M
            within = active or sp.start_s - s <= APPROACH_M
            return (sp.tag if within else "lane_follow"), sp, active
    return "lane_follow", None, False


def situations(plan: RoutePlan, s: float, v: float, route_lights: dict[int, str],
               stopped_for_light: bool, ring_busy: bool, lead_gap_m: float,
               lead_speed: float) -> list[str]:
    """Situation tags of one step (subset of sample.TAGS, in TAGS order)."""
    tags = []
    red = stopped_for_light or any(
        0.0 <= sl - s <= RED_LIGHT_RANGE_M and route_lights.get(i, "g") in ("r", "y")
        for i, (sl, _, _) in enumerate(plan.stop_lines))
    if red:
        tags.append("red_light")
    if lead_gap_m < QUEUE_GAP_M and lead_speed < QUEUE_SPEED_MPS:
        tags.append("queue")
    if ring_busy:
        tags.append("roundabout_yield")
    limit = float(np.interp(s, plan.s, plan.speed_limit))
    if (not red and v >= FREE_FLOW_FRACTION * limit
            and lead_gap_m > FREE_FLOW_HEADWAY_S * max(v, 1.0)):
        tags.append("free_flow")
    return tags


def in_lane_change(plan: RoutePlan, s: float) -> bool:
    """Inside or within 40 m before a route lane change (the early_lane_change tag)."""
    return any(a - 5.0 <= s <= b + 5.0 or 0 <= a - s <= 40.0 for a, b in plan.lane_changes)


def standing(v: float, travel_m: float) -> bool:
    """The ego stands now (v [m/s]) and keeps standing (travel_m [m] in its 4 s future)."""
    return v < STANDING_MPS and travel_m < STANDING_TRAVEL_M


def step_period(cfg: Sampling, tag: str, active: bool, situation: list[str],
                still: bool) -> int:
    """[steps] sampling period of a step with this maneuver tag (active or approached) and
    these situations; ``still``: the ego stands for the next 4 s (``standing``)."""
    if still:
        return cfg.steps(cfg.standing_period_s)
    if tag == "lane_follow":
        period = cfg.follow_period_s
    elif not active:
        period = cfg.approach_period_s
    elif tag in ("turn_left", "turn_right"):
        period = cfg.turn_period_s
    elif tag == "roundabout":
        period = cfg.roundabout_period_s
    else:
        period = cfg.junction_period_s
    if any(t in SITUATION_TAGS for t in situation):
        period = min(period, cfg.situation_period_s)
    if "free_flow" in situation:
        period = min(period, cfg.free_flow_period_s)
    return cfg.steps(period)


# what a maneuver on a route is worth when routes are chosen (rarer kinds more)
ROUTE_WEIGHTS = {"turn_left": 4.0, "turn_right": 3.0, "roundabout": 2.0, "keep_lane": 4.0,
                 "highway": 2.0, "straight_junction": 1.5, "lane_follow": 0.0}


def choose_route_score(plan: RoutePlan) -> float:
    """How much a route offers the junction recipe: its maneuvers (ROUTE_WEIGHTS) and lit
    stop lines (0.5 each)."""
    weight = ROUTE_WEIGHTS
    return (sum(weight[maneuver_tag(int(m[1]), int(m[2]))] for m in plan.maneuvers)
            + 0.5 * len(plan.stop_lines))


@dataclass(frozen=True)
class Drift:
    """The history of a displaced ego: its lateral offset grows from 0 (slope 0) at s0 to d0
    with slope tan(psi0) at s1 (cubic Hermite); before s0 it is 0. ``offsets`` as
    ``expert.Recovery``."""
    s0: float
    s1: float
    d0: float
    psi0: float

    def offsets(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        span = self.s1 - self.s0
        u = np.clip((np.asarray(s, dtype=np.float64) - self.s0) / span, 0.0, 1.0)
        m1 = math.tan(self.psi0) * span
        h = self.d0 * (3 * u * u - 2 * u ** 3) + m1 * (u ** 3 - u * u)
        dh = self.d0 * (6 * u - 6 * u * u) + m1 * (3 * u * u - 2 * u)
        return h, dh / span


@dataclass(frozen=True)
class _Parallel:
    """A constant displacement (the history of a displaced ego that hardly moved)."""
    d0: float
    psi0: float

    def offsets(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n = np.shape(s)
        return np.full(n, self.d0), np.full(n, math.tan(self.psi0))


DRIFT_MIN_M = 2.0  # [m] history shorter than this is displaced in parallel, not drifted


def history_shift(s_first: float, s_now: float, d0: float, psi0: float) -> Drift | _Parallel:
    """The lateral offset function of a displaced ego's history (first history frame to now)."""
    if s_now - s_first < DRIFT_MIN_M:
        return _Parallel(d0, psi0)
    return Drift(s_first, s_now, d0, psi0)


def draw_displacement(rng: random.Random, cfg: Sampling) -> tuple[float, float]:
    """(lateral [m], heading [rad]) displacement: |lateral| uniform in recovery_lateral_m with
    a random side, heading uniform in +- recovery_heading_rad."""
    lo, hi = cfg.recovery_lateral_m
    d0 = rng.uniform(lo, hi) * rng.choice((-1.0, 1.0))
    return d0, rng.uniform(-cfg.recovery_heading_rad, cfg.recovery_heading_rad)


def recovery_comfortable(expert: ExpertDriver, rec: Recovery, s_steps: np.ndarray,
                         v_steps: np.ndarray,
                         max_extra_curvature: float = RECOVERY_MAX_EXTRA_CURVATURE) -> bool:
    """True if the way back, driven at the expert's own 10 Hz arc lengths ``s_steps`` and
    speeds ``v_steps``, keeps yaw rate, lateral acceleration and the curvature it adds to the
    route's within the RECOVERY_* bounds (the added curvature within ``max_extra_curvature``
    [1/m])."""
    poses = expert.poses(s_steps, shift=rec)
    base = expert.poses(s_steps)
    yaw = np.unwrap(poses[:, 2])
    yaw_rate = np.gradient(yaw, STEP_S)
    if np.any(np.abs(yaw_rate) > RECOVERY_MAX_YAW_RATE):
        return False
    if np.any(np.abs(v_steps * yaw_rate) > RECOVERY_MAX_LAT_ACCEL):
        return False
    ds = np.hypot(*np.gradient(poses[:, :2], axis=0).T)
    ds_base = np.hypot(*np.gradient(base[:, :2], axis=0).T)
    moving = (ds > 1e-3) & (ds_base > 1e-3)
    if moving.sum() < 3:
        return True
    k = np.gradient(yaw)[moving] / ds[moving]
    k_base = np.gradient(np.unwrap(base[:, 2]))[moving] / ds_base[moving]
    return bool(np.all(np.abs(k - k_base) <= max_extra_curvature))


def recovery_for(expert: ExpertDriver, s_steps: np.ndarray, v_steps: np.ndarray, d0: float,
                 psi0: float, max_extra_curvature: float = RECOVERY_MAX_EXTRA_CURVATURE
                 ) -> Recovery | None:
    """The shortest comfortable ``Recovery`` from displacement (d0, psi0) at s_steps[0]: its
    length from RECOVERY_TIME_S at the current speed up to RECOVERY_MAX_TIME_S (x 1.25 a
    try); None if none is comfortable (recovery_comfortable with ``max_extra_curvature``)."""
    v = float(v_steps[0])
    length = max(RECOVERY_MIN_LENGTH_M, RECOVERY_TIME_S * v)
    longest = max(RECOVERY_MIN_LENGTH_M, RECOVERY_MAX_TIME_S * v)
    while length <= longest * 1.0001:
        rec = Recovery(float(s_steps[0]), length, d0, psi0)
        if recovery_comfortable(expert, rec, s_steps, v_steps, max_extra_curvature):
            return rec
        length *= 1.25
    return None


def recovery_clear(poses: np.ndarray, parts: list[np.ndarray], objects: np.ndarray,
                   objects_future: np.ndarray) -> bool:
    """True if the ego box at each pose (row 0: now, rows 1..8: the future at 0.5 s steps)
    lies inside the drivable ``parts`` and overlaps no object (now: ``objects``; later: their
    poses in ``objects_future``, objects that left are ignored)."""
    area = collision.DrivableArea(parts)
    for j, pose in enumerate(poses):
        if not area.ContainsBox(collision.Box2(*checks.ego_box(pose))):
            return False
        if len(objects) == 0:
            continue
        objs = objects.copy()
        if j > 0:
            fut = objects_future[:, j - 1]
            keep = np.all(np.isfinite(fut), axis=1)
            objs = objs[keep]
            objs[:, :3] = fut[keep]
        if checks.ego_collides(pose, objs):
            return False
    return True


def can_recover(v: float, travel_m: float) -> bool:
    """A recovery sample needs a moving ego that drives far enough in its 4 s future."""
    return v >= RECOVERY_MIN_SPEED_MPS and travel_m >= RECOVERY_MIN_TRAVEL_M


def tag_counts(tags: list[str]) -> dict[str, int]:
    """Histogram over MANEUVER_TAGS (every tag present, zeros included)."""
    out = {t: 0 for t in MANEUVER_TAGS}
    for t in tags:
        out[t] = out.get(t, 0) + 1
    return out
