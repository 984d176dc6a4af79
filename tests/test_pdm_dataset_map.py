"""What the open-loop evaluation reads from a dataset's own SUMO network (sng.eval.data): lane
speed limits and the ego lane's limit (the reference planner's target speeds)."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from sng.eval.data import ego_lane_speed_limit, lane_speed_limits

NET = """<net>
  <edge id="e0"><lane id="e0_0" index="0" speed="13.89" length="100" shape="0,0 100,0"/></edge>
  <edge id="e1"><lane id="e1_0" index="0" speed="8.33" length="100" shape="100,3 0,3"/></edge>
  <edge id=":j" function="internal"><lane id=":j_0" index="0" speed="3.65" length="5"
    shape="100,0 103,2"/></edge>
</net>"""

EAST = np.array([[0.0, 0.0], [100.0, 0.0]])
WEST = np.array([[100.0, 3.0], [0.0, 3.0]])


def sample(x: float, y: float, yaw: float, lanes, ids) -> SimpleNamespace:
    return SimpleNamespace(ego_pose=np.array([x, y, yaw]), lanes=lanes, lane_ids=ids)


def test_lane_speed_limits(tmp_path: Path) -> None:
    path = tmp_path / "tiny.net.xml"
    path.write_text(NET)
    assert lane_speed_limits(path) == {"e0_0": 13.89, "e1_0": 8.33, ":j_0": 3.65}


@pytest.mark.parametrize("name, pose, lanes, ids, expected", [
    ("empty", (50, 0, 0), [], [], None),
    ("one lane", (50, 0.5, 0), [EAST], ["e0_0"], 13.89),
    ("nearest lane against the heading is skipped", (50, 2.5, 0), [EAST, WEST],
     ["e0_0", "e1_0"], 13.89),
    ("heading west", (50, 0.5, np.pi), [EAST, WEST], ["e0_0", "e1_0"], 8.33),
    ("duplicates", (50, 0.5, 0), [EAST, EAST], ["e0_0", "e0_0"], 13.89),
    ("unknown id", (50, 0.5, 0), [EAST], ["zz"], None),
    ("one-point lane", (50, 0.5, 0), [EAST[:1]], ["e0_0"], None),
    ("NaN pose", (np.nan, 0.5, 0), [EAST], ["e0_0"], None),
])
def test_ego_lane_speed_limit(name, pose, lanes, ids, expected) -> None:
    limits = {"e0_0": 13.89, "e1_0": 8.33}
    assert ego_lane_speed_limit(sample(*pose, lanes, ids), limits) == expected, name
