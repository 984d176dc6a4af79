"""Python side of the C++ runtime (cpp/runtime, ``build/bin/sng_planner``).

- :mod:`sng.runtime.messages`: numpy <-> LCM message helpers for the planner's inputs and outputs.
- :mod:`sng.runtime.path_follower`: a small TorchScript reference model with the exported-model
  contract (tests, benchmarks and the demo fallback when no trained model is present).
- :mod:`sng.runtime.closed_loop`: a kinematic closed loop that drives an ego with the
  trajectories ``sng_planner --lcm`` publishes.
"""
