"""Evaluation of planners on the project's world (issue 5).

- `sng.eval.pdm`: NAVSIM v1.1 PDM score (NC, DAC, TTC, C, EP) of ego-frame plans.
- `sng.eval.reference`: PDM-Closed-style reference planner (EP's reference, also a baseline).
- `sng.eval.navigation`: navigation-following metrics (route adherence, wrong branch, success by
  maneuver type).
- `sng.eval.openloop`: L2 at 1/2/3 s and Bench2Drive's Avg. L2.
- `sng.eval.planners`: the Planner protocol and the baselines.
- `sng.eval.cli`: `sng-eval` (JSON, markdown and plots under --out).
See README.md in this folder.
"""
