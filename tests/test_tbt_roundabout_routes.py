"""Roundabout routes of the traffic world carry their exit, and the TBT says it until it is taken.

The world (sng.world.routing) emits, for each roundabout a route enters, a hint-only maneuver
(action none, hint take-roundabout-exit, the entry's exit number) where the route leaves the
ring; the SNG core keeps "take the Nth exit" with the distance to that point as the current
instruction on the ring, and names the maneuver after the roundabout as the next one.
"""

from __future__ import annotations

import numpy as np
import pytest

from sng.enums import Action, Hint

pytest.importorskip("sng._sng_core", reason="SNG core bindings not built")

from sng import core
from sng.world import maps, routing
from sng.world.network import RoadNetwork


@pytest.fixture(scope="module")
def town(tmp_path_factory) -> RoadNetwork:
    return RoadNetwork(maps.build_map("roundabout", 7, tmp_path_factory.mktemp("rb")))


def _plans(rn: RoadNetwork) -> list[routing.RoutePlan]:
    plans = []
    for e_in in [e for e in rn.drivable_edges if e.getID().startswith("in")]:
        for e_out in [e for e in rn.drivable_edges if e.getID().startswith("out")]:
            try:
                plans.append(routing.plan_route(
                    rn, routing.shortest_edges(rn, e_in.getID(), e_out.getID())))
            except routing.NoRouteError:
                continue
    return plans


def test_each_roundabout_entry_is_followed_by_its_exit(town):
    ring = town.roundabout_edges
    checked = 0
    for plan in _plans(town):
        man = plan.maneuvers
        for k in np.flatnonzero(man[:, 1] == Action.ENTER_ROUNDABOUT):
            if k + 1 >= len(man):
                continue
            # the route leaves that ring: the next maneuver is its exit, with the same number
            exit_m = man[k + 1]
            assert exit_m[1] == Action.NONE, (plan.edges, man)
            assert exit_m[2] == Hint.TAKE_ROUNDABOUT_EXIT
            assert int(exit_m[3]) == int(man[k][3]) >= 1
            # at the exit's s the route is on the ring's last edge or the exit junction, and
            # 15 m further it is off the ring
            assert plan.lane_id_at(exit_m[0] - 1.0).rsplit("_", 1)[0] in ring
            assert plan.lane_id_at(exit_m[0] + 15.0).rsplit("_", 1)[0] not in ring
            assert exit_m[0] > man[k][0]
            checked += 1
        # the SNG core accepts the route (exit numbers only on entries and exits)
        route = core.Route(plan.xy, man)
        assert sum(core.IsRoundaboutExit(m) for m in route.maneuvers) == int(
            np.sum(man[:, 2] == Hint.TAKE_ROUNDABOUT_EXIT) - np.sum(
                man[:, 1] == Action.ENTER_ROUNDABOUT))
    assert checked >= 3


def test_tbt_on_the_ring_says_the_exit_until_it_is_taken(town):
    checked = 0
    for plan in _plans(town):
        man = plan.maneuvers
        entries = np.flatnonzero(man[:, 1] == Action.ENTER_ROUNDABOUT)
        if not len(entries) or entries[0] + 1 >= len(man):
            continue
        k = entries[0]
        s_in, s_out, n = man[k][0], man[k + 1][0], int(man[k][3])
        route = core.Route(plan.xy, man)
        ordinal = core.Ordinal(n)
        before = core.ComputeTbt(route, s_in - 30.0, 8.0)
        assert core.TbtText(before).startswith("In 30 m (4 s), enter the roundabout and "
                                               f"take the {ordinal} exit.")
        after_entry = man[k + 2] if k + 2 < len(man) else None
        for s in np.linspace(s_in + 0.5, s_out, 5):
            tbt = core.ComputeTbt(route, float(s), 6.0)
            text = core.TbtText(tbt)
            assert (tbt.current_action, tbt.hint, tbt.exit_number) == (
                core.Action.kNone, core.Hint.kTakeRoundaboutExit, n), text
            assert tbt.distance_m == pytest.approx(s_out - s)
            assert f"take the {ordinal} exit." in text and "Continue" not in text
            if after_entry is not None:
                assert tbt.next_action == core.Action(int(after_entry[1]))
                assert before.next_action == tbt.next_action  # the entry's next is the same
        past = core.ComputeTbt(route, float(s_out) + 0.5, 6.0)
        assert past.hint != core.Hint.kTakeRoundaboutExit or past.current_action != \
            core.Action.kNone
        checked += 1
    assert checked >= 3
