"""``sng-log``: read a planner log.

    sng-log summary LOG [--json OUT]      channels, rates, gaps, status counts, latency
    sng-log plot LOG [--out DIR]          speed, acceleration, jerk, lateral offset, status,
                                          cycle time as PNGs (default DIR: LOG without .lcmlog,
                                          + _plots)
    sng-log video LOG [--out FILE] [--fps F] [--hfov DEG] [--max-frames N]
                                          bird's-eye view + camera with plan and navigation path

Channel options (``--ego-state``, ``--route``, ``--image``, ``--objects``, ``--trajectory``,
``--sng``, ``--status``) pick a channel for a role when the log has several of its type or other
names. Exit codes: 0 done, 2 bad arguments or a file that is not an LCM log (one line on stderr).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from sng.log import reader


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="sng-log", description="Read a planner log (.lcmlog).")
    sub = ap.add_subparsers(dest="command", required=True)

    def add(name: str, help_text: str) -> argparse.ArgumentParser:
        p = sub.add_parser(name, help=help_text)
        p.add_argument("log", type=Path, help="an .lcmlog file")
        for role in reader.ROLES:
            p.add_argument(f"--{role.replace('_', '-')}", dest=f"ch_{role}", metavar="CHANNEL",
                           help=f"channel of the {reader.ROLES[role][0]} messages")
        return p

    p = add("summary", "channels, rates, gaps, status counts, latency")
    p.add_argument("--json", type=Path, help="also write the summary as JSON here")
    p = add("plot", "PNG plots")
    p.add_argument("--out", type=Path, help="folder for the PNGs")
    p = add("video", "bird's-eye view + camera video")
    p.add_argument("--out", type=Path, help="video file (.mp4; .avi where mp4 cannot be written)")
    p.add_argument("--fps", type=float, help="frames per second (default: the planning rate)")
    p.add_argument("--hfov", type=float, help="camera horizontal field of view [deg] (default: "
                   "the world's front camera, 90)")
    p.add_argument("--max-frames", type=int, help="stop after this many frames")
    return ap


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    channels = {r: getattr(args, f"ch_{r}") for r in reader.ROLES}
    roles = {"summary": ("ego_state", "trajectory", "status"),
             "plot": ("ego_state", "route", "trajectory", "sng", "status"),
             "video": tuple(reader.ROLES)}[args.command]
    try:
        log = reader.load(args.log, roles, channels)
    except ValueError as err:
        print(f"sng-log: {err}", file=sys.stderr)
        return 2
    stem = args.log.with_suffix("")
    if args.command == "summary":
        from sng.log.summary import format_text, summarize

        s = summarize(log)
        print(format_text(s))
        if args.json:
            args.json.parent.mkdir(parents=True, exist_ok=True)
            args.json.write_text(json.dumps(s, indent=2) + "\n")
        return 0
    if args.command == "plot":
        from sng.log.plots import plot_all

        for path in plot_all(log, args.out or Path(f"{stem}_plots")):
            print(path)
        return 0
    from sng.log.video import write_video

    try:
        path, n = write_video(log, args.out or Path(f"{stem}.mp4"), args.fps, args.hfov,
                              args.max_frames)
    except ValueError as err:
        print(f"sng-log: {err}", file=sys.stderr)
        return 2
    print(f"{path}: {n} frames")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
