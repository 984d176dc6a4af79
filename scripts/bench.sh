#!/usr/bin/env bash
# Every benchmark the build has (Google Benchmark programs build/bin/*_benchmark) and the
# Python benchmark scripts (python/benchmarks/*.py). Numbers are printed as tables; quote
# ratios against the baselines each benchmark measures in the same run.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${SNG_BUILD_DIR:-$PWD/build}
shopt -s nullglob
for b in "$BUILD"/bin/*_benchmark; do
  echo "== $(basename "$b")"
  "$b" --benchmark_min_time=0.2
done
for b in python/benchmarks/*.py; do
  echo "== $b"
  .venv/bin/python "$b"
done
