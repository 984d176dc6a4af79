"""The message contract's enumerations as ``IntEnum`` classes, built from the LCM types.

The values come from the generated LCM classes (``lcm_types/*.lcm`` through lcm-gen), so Python
holds no copy of them; ``tests/test_enums.py`` compares every member, and the C++ enums bound
in ``sng.core``, with the ``.lcm`` files. Member names are the constants' names less their
prefix: ``Action.TURN_LEFT == sng.maneuver_t.ACTION_TURN_LEFT == 3``.

    from sng.enums import Action, Hint
    if int(row[MAN_ACTION]) == Action.ENTER_ROUNDABOUT: ...
    Action(3).name.lower()    # "turn_left"
"""

from __future__ import annotations

from enum import IntEnum

import sng


def _from_lcm(name: str, lcm_type: type, prefix: str) -> type[IntEnum]:
    members = {k[len(prefix):]: getattr(lcm_type, k) for k in dir(lcm_type)
               if k.startswith(prefix) and isinstance(getattr(lcm_type, k), int)}
    if not members:
        raise ImportError(f"sng.enums: {lcm_type.__name__} has no {prefix}* constants (is the "
                          "build's generated LCM code current?)")
    return IntEnum(name, sorted(members.items(), key=lambda kv: kv[1]), module=__name__)


#: maneuver_t.ACTION_*: what the driver does at a maneuver
Action = _from_lcm("Action", sng.maneuver_t, "ACTION_")
#: maneuver_t.HINT_*: supplementary information of a maneuver
Hint = _from_lcm("Hint", sng.maneuver_t, "HINT_")
#: object_t.CLASS_*: what an object is
ObjectClass = _from_lcm("ObjectClass", sng.object_t, "CLASS_")
#: sng_t.COMMAND_*: the NAVSIM driving command (one-hot order left, forward, right, unknown)
Command = _from_lcm("Command", sng.sng_t, "COMMAND_")
#: trajectory_t.STATUS_*: why the planner published what it published
Status = _from_lcm("Status", sng.trajectory_t, "STATUS_")
#: planner_status_t.HEALTH_*
Health = _from_lcm("Health", sng.planner_status_t, "HEALTH_")
#: image_t.ENCODING_*
Encoding = _from_lcm("Encoding", sng.image_t, "ENCODING_")
#: traffic_light_t.STATE_*: what a traffic light shows
LightState = _from_lcm("LightState", sng.traffic_light_t, "STATE_")

#: every enumeration above with the LCM type and prefix it comes from (tests/test_enums.py)
FROM_LCM = {Action: ("maneuver_t", "ACTION_"), Hint: ("maneuver_t", "HINT_"),
            ObjectClass: ("object_t", "CLASS_"), Command: ("sng_t", "COMMAND_"),
            Status: ("trajectory_t", "STATUS_"), Health: ("planner_status_t", "HEALTH_"),
            Encoding: ("image_t", "ENCODING_"), LightState: ("traffic_light_t", "STATE_")}


def names(enum: type[IntEnum]) -> dict[int, str]:
    """{value: lower-case name}, e.g. names(Action)[3] == "turn_left" (report tables)."""
    return {int(m): m.name.lower() for m in enum}
