"""The expert's speed decisions on hand-made routes (sng.world.expert): what it yields to (a car
standing in the next lane is not in its way, a car crossing its path in front of a standing ego
is) and when it brakes (late and firm for what the route fixes, red lights and curves)."""

import math

import numpy as np

from sng.world.expert import Environment, ExpertDriver, ExpertParams, ExpertState
from sng.world.routing import RESAMPLE_M, RoutePlan, arc_length


def _plan(xy: np.ndarray, stop_lines=()) -> RoutePlan:
    s = arc_length(xy)
    return RoutePlan(edges=["e"], xy=xy, s=s, maneuvers=np.zeros((0, 4)),
                     speed_limit=np.full(len(s), 13.9), lane_at=[(0.0, float(s[-1]), "e_0")],
                     stop_lines=list(stop_lines))


def _straight(length_m: float = 300.0, stop_lines=()) -> ExpertDriver:
    x = np.arange(0.0, length_m + 1e-9, RESAMPLE_M)
    return ExpertDriver(_plan(np.c_[x, np.zeros_like(x)], stop_lines))


def _car(x: float, y: float, yaw: float = 0.0, vx: float = 0.0, vy: float = 0.0,
         oid: int = 1) -> np.ndarray:
    """One object row (sample.OBJ_* columns: x, y, yaw, length, width, height, vx, vy, class,
    id)."""
    return np.array([[x, y, yaw, 5.0, 1.8, 1.5, vx, vy, 1.0, float(oid)]])


def test_a_car_standing_in_the_next_lane_is_not_in_the_way():
    # a queue waits in the lane beside (3.0 m centre to centre, as on a city street with 3.0 m
    # lanes): standing where it is, its prediction carries no extra margin, so the expert
    # does not stop behind it (it did: its future corridor was 1.2 m wider than the present)
    expert = _straight()
    st = ExpertState(s=50.0, v=0.0)
    front = expert.lateral.front(st.s)
    beside = Environment(_car(front + 12.0, 3.0))
    gap, _, crossing = expert.give_way.obstacles(st, beside)
    assert math.isinf(gap) and not crossing
    a, _ = expert.desired_accel(st, beside)
    assert a > 0.5                                      # it drives on
    # the same car in the ego's own lane is the vehicle ahead
    gap, v_lead, crossing = expert.give_way.obstacles(st, Environment(_car(front + 12.0, 0.0)))
    assert gap == np.float64(gap) and 9.0 < gap < 10.0 and not crossing and v_lead == 0.0


def test_a_car_that_crosses_before_a_creeping_ego_has_cleared_is_yielded_to():
    # the ego stands 3 m before a crossing road; a car on it arrives in 3 s: the ego's front
    # would be there in time, but not its rear out of the car's way (~3.5 s from standstill)
    expert = _straight()
    st = ExpertState(s=50.0, v=0.0)
    front = expert.lateral.front(st.s)
    x_cross = front + 3.0 + 0.9                          # the crossing car's near side 3 m ahead
    speed = 12.0
    car = _car(x_cross, -speed * 3.0, yaw=math.pi / 2, vy=speed)
    gap, _, crossing = expert.give_way.obstacles(st, Environment(car))
    assert crossing and gap < 3.5
    a, _ = expert.desired_accel(st, Environment(car))
    assert a <= 0.0                                      # it waits
    # a car 6 s away leaves time to cross
    far = _car(x_cross, -speed * 6.0, yaw=math.pi / 2, vy=speed)
    gap, _, crossing = expert.give_way.obstacles(st, Environment(far))
    assert math.isinf(gap) and not crossing


def test_a_red_light_is_braked_for_late_and_firm():
    # at 10 m/s a red line 60 m ahead needs 0.9 m/s^2: not yet (brake_onset 1.3; it braked at
    # 0.6, a long crawl that loses progress against the reference); 28 m ahead it brakes
    p = ExpertParams()
    line_s = 150.0
    expert = _straight(stop_lines=[(line_s, "tls", 0)])
    lights = {0: "r"}

    def accel(front_to_line_m: float, v: float) -> float:
        st = ExpertState(s=line_s - front_to_line_m - expert.lateral.front(0.0), v=v)
        return expert.desired_accel(st, Environment(np.zeros((0, 10)), lights))[0]

    assert accel(60.0 + p.stop_margin, 10.0) >= 0.0
    assert accel(28.0 + p.stop_margin, 10.0) < -p.brake_onset
    # it stops before the line, braking firmly but well inside the normal limit (max_decel)
    st = ExpertState(s=line_s - 80.0 - expert.lateral.front(0.0), v=10.0)
    env = Environment(np.zeros((0, 10)), lights)
    decel = []
    for _ in range(300):
        st = expert.step(st, env)
        decel.append(-st.a)
    assert st.v < 0.05 and expert.lateral.front(st.s) < line_s
    assert max(decel) < p.comfort_decel + 0.5 < p.max_decel


def test_a_creeping_ego_yields_to_an_oncoming_car_that_drifts_onto_its_path():
    # the car enters the widened corridor 24 m ahead (where the ego would be much later) and
    # is on the ego's path 3-6 m ahead 2 s later: a meeting there, so the creeping ego waits (it
    # went on, judging the meeting by the first point alone)
    expert = _straight()
    st = ExpertState(s=50.0, v=1.0)
    front = expert.lateral.front(st.s)
    car = _car(front + 30.0, 3.0, yaw=math.pi, vx=-12.0, vy=-0.6)
    gap, _, crossing = expert.give_way.obstacles(st, Environment(car))
    assert crossing and 2.0 < gap < 7.0
    assert expert.desired_accel(st, Environment(car))[0] < 0.0
    # the same car staying in its lane (3 m off) is no meeting
    gap, _, crossing = expert.give_way.obstacles(st, Environment(_car(front + 30.0, 3.0,
                                                                      yaw=math.pi, vx=-12.0)))
    assert math.isinf(gap) and not crossing


def _curve_route() -> np.ndarray:
    """150 m straight east, a 90 deg left turn of radius 10 m, 100 m straight north."""
    a = np.arange(0.0, 150.0, RESAMPLE_M)
    straight = np.c_[a, np.zeros_like(a)]
    phi = np.arange(0.0, math.pi / 2, RESAMPLE_M / 10.0)
    arc = np.c_[150.0 + 10.0 * np.sin(phi), 10.0 - 10.0 * np.cos(phi)]
    b = np.arange(0.0, 100.0 + 1e-9, RESAMPLE_M)
    north = np.c_[np.full_like(b, 160.0), 10.0 + b]
    return np.concatenate([straight, arc, north])


def test_the_expert_brakes_for_a_curve_late_smoothly_and_in_time():
    p = ExpertParams()
    expert = ExpertDriver(_plan(_curve_route()))
    v_curve = math.sqrt(p.max_lat_accel * 10.0)          # 5.5 m/s (yaw rate allows 8)
    st = ExpertState(s=40.0, v=10.0)
    env = Environment(np.zeros((0, 10)))
    log = []
    while st.s < 160.0:                                  # the arc: 150-165.7 m
        st = expert.step(st, env)
        log.append((st.s, st.v, st.a))
    s, v, a = np.array(log).T
    k = int(np.argmax(a < -0.3))
    # braking starts late, so that it is firm: on average over 0.8 m/s^2 from there to the
    # curve (the old onset, 0.6 m/s^2, braked at 0.7 from ~95 m before it)
    i = int(np.searchsorted(s, 150.0))
    mean_decel = (v[k] ** 2 - v[i] ** 2) / (2.0 * (150.0 - s[k]))
    assert mean_decel > 0.8
    assert -a.min() < p.comfort_decel                    # and stays comfortable
    assert v[s > 152.0].max() < v_curve + 0.3            # the curve is driven at its speed
    # no speed peak: from the first braking step on the speed only falls
    assert np.all(np.diff(v[k:i]) <= 1e-9)
