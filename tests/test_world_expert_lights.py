"""The expert's light stops (sng.world.expert.GiveWayPolicy.light_stops) on a straight route."""

import numpy as np

from sng.world.expert import Environment, ExpertDriver, ExpertState
from sng.world.routing import RESAMPLE_M, RoutePlan

LINE_S = 100.0  # [m] route arc length of the stop line


def _expert() -> ExpertDriver:
    s = np.arange(0.0, 200.0 + 1e-9, RESAMPLE_M)
    plan = RoutePlan(edges=["e"], xy=np.c_[s, np.zeros_like(s)], s=s,
                     maneuvers=np.zeros((0, 4)), speed_limit=np.full_like(s, 13.9),
                     lane_at=[(0.0, 200.0, "e_0")], stop_lines=[(LINE_S, "tls", 0)])
    return ExpertDriver(plan)


def _stops(expert: ExpertDriver, front_to_line_m: float, v: float, state: str) -> list[float]:
    front = expert.lateral.front(0.0)
    st = ExpertState(s=LINE_S - front_to_line_m - front, v=v)
    return expert.give_way.light_stops(st, Environment(objects=np.zeros((0, 10)),
                                                       light_states={0: state}))


def test_red_holds_an_ego_that_stopped_inside_the_stop_margin():
    expert = _expert()
    margin = expert.params.stop_margin
    # stood 1.0 m before the line, 0.5 m past its stop target (the tracker's lag overshoots):
    # the red light still holds it (it crept over the red line once this was skipped)
    d = _stops(expert, 1.0, 0.01, "r")
    assert len(d) == 1 and np.isclose(d[0], 1.0 - margin)
    assert np.allclose(_stops(expert, margin + 5.0, 0.0, "r"), [5.0])
    assert _stops(expert, 1.0, 0.01, "g") == []


def test_a_light_behind_the_front_or_out_of_reach_is_not_a_stop():
    expert = _expert()
    assert _stops(expert, -0.2, 2.0, "r") == []    # the front is over the line
    assert _stops(expert, 151.0, 10.0, "r") == []  # out of reach
    # too fast to stop before it: not a stop (it is run, and counted by the world)
    assert _stops(expert, 2.0, 13.0, "r") == []


def _rollout_front_s(expert: ExpertDriver, front_to_line_m: float, v: float, a: float,
                     state: str) -> float:
    """[m] the front bumper's arc length after a 4 s rollout from there, the light held."""
    front = expert.lateral.front(0.0)
    st = ExpertState(s=LINE_S - front_to_line_m - front, v=v, a=a)
    env = Environment(objects=np.zeros((0, 10)), light_states={0: state})
    return expert.rollout(st, env, 4.0)[-1].s + front


def test_a_red_line_too_close_for_normal_braking_is_not_run_if_a_hard_stop_can_make_it():
    expert = _expert()
    # creeping at 1.6 m/s (accelerating), 1 m before a red line: normal braking cannot stop
    # before the stop margin, so light_stops lets it go; a hard stop ends before the line
    assert _stops(expert, 1.0, 1.6, "r") == []
    end = _rollout_front_s(expert, 1.0, 1.6, 0.5, "r")
    assert end < LINE_S - 0.2
    states = expert.rollout(ExpertState(s=LINE_S - 1.0 - expert.lateral.front(0.0), v=1.6, a=0.5),
                            Environment(objects=np.zeros((0, 10)), light_states={0: "r"}), 1.0)
    assert states[0].emergency and states[0].stopped_for_light
    # green: it drives on; too fast for even a hard stop: it goes (counted by the world)
    assert _rollout_front_s(expert, 1.0, 1.6, 0.5, "g") > LINE_S + 5.0
    assert _rollout_front_s(expert, 2.0, 13.0, 0.0, "r") > LINE_S
