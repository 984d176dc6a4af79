"""Reading planner logs: ``sng-log summary|plot|video LOG`` (``python -m sng.log``).

Any ``.lcmlog`` works (lcm-logger, ``sng_planner --replay``, the demo's): channels are matched
to roles by their type's fingerprint (the node's default channel names first), so a log with
other channel names or only some of the channels still reads.

- ``sng.log.reader.load(path)`` -> ``Log``: per channel the receive times and sizes, per role
  (ego_state, route, image, objects, trajectory, sng, status) the decoded messages.
- ``sng.log.summary.summarize(log)`` -> dict: rates, gaps, status counts, ego state -> trajectory
  latency, cycle times.
- ``sng.log.plots.plot_all(log, out_dir)``: speed, acceleration, jerk, lateral offset to the
  route, status timeline, cycle time as PNGs.
- ``sng.log.video.write_video(log, out)``: bird's-eye view + camera with plan and navigation
  path, one frame per trajectory.
"""
