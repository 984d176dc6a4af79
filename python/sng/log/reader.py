"""Reading any ``.lcmlog`` (lcm-logger, ``sng_planner --replay``, the demo): events, channel
types found by fingerprint (as lcm-spy finds them), the project's messages decoded by role."""

from __future__ import annotations

import struct
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

import lcm

from sng import bus

#: The roles a planner log has, the type of each and the channel the node uses by default.
ROLES = {"ego_state": ("ego_state_t", "EGO_STATE"), "route": ("route_t", "ROUTE"),
         "image": ("image_t", "CAMERA_FRONT"), "objects": ("object_list_t", "OBJECTS"),
         "traffic_lights": ("traffic_light_list_t", "TRAFFIC_LIGHTS"),
         "route_lanes": ("route_lanes_t", "ROUTE_LANES"),
         "trajectory": ("trajectory_t", "TRAJECTORY"), "sng": ("sng_t", "SNG"),
         "status": ("planner_status_t", "PLANNER_STATUS")}


LOG_SYNC = bytes.fromhex("EDA1DA01")  # every event of an LCM log file starts with it


@dataclass
class Channel:
    name: str
    type_name: str | None = None  # "sng.trajectory_t"; None: not a project type
    times_us: list[int] = field(default_factory=list)  # log timestamps (receive time)
    sizes: list[int] = field(default_factory=list)
    undecodable: int = 0


@dataclass
class Log:
    """Every channel's timing, and the decoded messages of the roles asked for: per role a list
    of (log timestamp [us], message), in log order."""

    path: Path
    channels: dict[str, Channel]
    messages: dict[str, list[tuple[int, object]]]
    role_channels: dict[str, str]  # role -> channel the messages came from
    first_us: int = 0
    last_us: int = 0

    @property
    def duration_s(self) -> float:
        return (self.last_us - self.first_us) * 1e-6

    def rel_s(self, t_us: int) -> float:
        return (t_us - self.first_us) * 1e-6


def _role_channels(types: dict[str, str | None], wanted: dict[str, str | None]) -> dict[str, str]:
    """For each role, the channel given in `wanted`, else the default name when it carries the
    type, else the first channel (by name) that does."""
    out = {}
    for role, (type_name, default) in ROLES.items():
        if wanted.get(role):
            out[role] = wanted[role]
            continue
        full = "sng." + type_name
        if types.get(default) == full:
            out[role] = default
        else:
            cands = sorted(ch for ch, t in types.items() if t == full)
            if cands:
                out[role] = cands[0]
    return out


def load(path: str | Path, roles: tuple[str, ...] = tuple(ROLES),
         channels: dict[str, str | None] | None = None) -> Log:
    """Reads the log at `path` (two passes: channel types first, then the messages of `roles`).
    `channels` overrides the channel of a role ({"image": "CAMERA_REAR"}). Raises ValueError
    when the file is not an LCM log."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: no such log file")
    with open(path, "rb") as f:
        head = f.read(4)
    if head and head != LOG_SYNC:
        raise ValueError(f"{path}: not an LCM log (it does not start with an event's sync word)")
    by_fp = bus.lcm_type_by_fingerprint()
    chans: dict[str, Channel] = {}
    first = last = None
    try:
        log = lcm.EventLog(str(path), "r")
    except OSError as err:
        raise ValueError(f"{path}: cannot open as an LCM log ({err})") from None
    try:
        for ev in log:
            ch = chans.get(ev.channel)
            if ch is None:
                ch = chans[ev.channel] = Channel(ev.channel)
            cls = by_fp.get(bytes(ev.data[:8]))
            if ch.type_name is None and cls is not None:
                ch.type_name = f"sng.{cls.__name__}"
            ch.times_us.append(int(ev.timestamp))
            ch.sizes.append(len(ev.data))
            first = ev.timestamp if first is None else min(first, ev.timestamp)
            last = ev.timestamp if last is None else max(last, ev.timestamp)
    except (OSError, ValueError) as err:
        if not chans:
            raise ValueError(f"{path}: not an LCM log ({err})") from None
    finally:
        log.close()
    role_ch = _role_channels({n: c.type_name for n, c in chans.items()}, channels or {})
    wanted = {role_ch[r]: r for r in roles if r in role_ch}
    msgs: dict[str, list[tuple[int, object]]] = defaultdict(list)
    if wanted:
        log = lcm.EventLog(str(path), "r")
        try:
            for ev in log:
                role = wanted.get(ev.channel)
                if role is None:
                    continue
                cls = by_fp.get(bytes(ev.data[:8]))
                try:
                    if cls is None or f"sng.{cls.__name__}" != "sng." + ROLES[role][0]:
                        raise ValueError("wrong type")
                    msgs[role].append((int(ev.timestamp), cls.decode(ev.data)))
                except (ValueError, struct.error, IndexError, UnicodeDecodeError):
                    chans[ev.channel].undecodable += 1
        except (OSError, ValueError):
            pass  # a log cut short (the logger was killed): keep what was read
        finally:
            log.close()
    return Log(path, chans, dict(msgs), role_ch, first or 0, last or 0)
