#!/usr/bin/env bash
# The README demo (``make demo`` runs scripts/setup.sh first): the C++ planner with the shipped
# model in a closed loop over LCM on the default route; prints the driving and PDM scores and
# leaves runs/demo/demo.lcmlog and runs/demo/demo_strip.png. Arguments go to sng.runtime.demo.
set -euo pipefail
cd "$(dirname "$0")/.."
export PYTHONPATH="$PWD/python${PYTHONPATH:+:$PYTHONPATH}"
exec .venv/bin/python -m sng.runtime.demo "$@"
