#!/usr/bin/env bash
# The README main job (``make demo`` runs scripts/setup.sh first): the SUMO world and the C++
# planner sng_planner --lcm with the shipped model models/sng_vla_tiny.pt, closed loop over LCM
# on the default route (sng.runtime.demo.DEFAULT_ROUTE, a roundabout town route); prints the
# closed-loop Driving Score, the PDM score and navigation following of the plans, and leaves
# runs/demo/demo.lcmlog, demo_strip.png, demo.mp4 and demo.json. Arguments go to
# sng.runtime.demo (--route, --max-seconds, --out, --model, --synthetic; --help).
set -euo pipefail
cd "$(dirname "$0")/.."
export PYTHONPATH="$PWD/python${PYTHONPATH:+:$PYTHONPATH}"
exec .venv/bin/python -m sng.runtime.demo "$@"
