"""Python side of the C++ runtime (cpp/runtime, ``build/bin/sng_planner``).

- :mod:`sng.runtime.messages`: numpy <-> LCM message helpers for the planner's inputs and outputs.
- :mod:`sng.runtime.path_follower`: a small TorchScript reference model with the exported-model
  contract (geometry tests and benchmarks; the demo never substitutes it for the shipped model).
- :mod:`sng.runtime.closed_loop`: a kinematic closed loop that drives an ego with the
  trajectories ``sng_planner --lcm`` publishes; its scenes and route geometry come from the one
  hand-made scene builder, :mod:`sng.eval.handmade`.
- :mod:`sng.runtime.eval_planner`: ``CppPlanner``, the node behind the evaluation's planner
  protocol (open-loop suites and the SUMO closed-loop world).
- :mod:`sng.runtime.demo`: the README main job (``scripts/demo.sh``, ``make demo``): the SUMO
  world and ``sng_planner --lcm`` with the shipped model; :mod:`sng.runtime.demo_synthetic` the
  kinematic scene without SUMO (``--synthetic``).
"""
