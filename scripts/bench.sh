#!/usr/bin/env bash
# `make bench`: every benchmark writes one JSON record (python/benchmarks/results.py: the command,
# commit, machine, load before and after, wall time) and the page docs/results.md is rendered from
# all the records at the end. Google Benchmark programs (build/bin/*_benchmark) keep their JSON;
# the Python benchmarks that print tables keep what they print (record kind "text").
#
# Environment:
#   BENCH=full         also the long measurements (issue-target sizes, closed-loop suite, QA on a
#                      dataset, the paper preset: several hours); the default run is sized to
#                      finish within ~20 min on an idle 2-core machine
#   BENCH_ONLY=a,b     only these records (names as printed, e.g. pdm_benchmark,sng_batch); the
#                      page is still rendered from every record in the folder
#   BENCH_DATA=DIR     a world dataset for the BENCH=full dataset benchmarks (skipped without it)
#   BENCH_MIN_TIME=S   Google Benchmark's --benchmark_min_time per case (default 0.2)
#   SNG_RESULTS_DIR    folder of the records (default docs/results)
#   SNG_RESULTS_PAGE   the page (default docs/results.md)
#   SNG_BUILD_DIR      the build (default build)
# A failing benchmark is reported and the others still run; the exit code is then 1.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${SNG_BUILD_DIR:-$PWD/build}
DIR=${SNG_RESULTS_DIR:-docs/results}
PAGE=${SNG_RESULTS_PAGE:-docs/results.md}
PY=${PYTHON:-.venv/bin/python}
export PYTHONPATH="$PWD/python${PYTHONPATH:+:$PYTHONPATH}"
TMP=$(mktemp -d /tmp/sng_bench.XXXXXX)
trap 'rm -rf "$TMP"' EXIT
RESULTS=(python/benchmarks/results.py)
failed=()
count=0

selected() { [[ -z "${BENCH_ONLY:-}" || ",$BENCH_ONLY," == *",$1,"* ]]; }

run_one() {  # NAME COMMAND...: a line of progress, the command, failures collected
  local name=$1
  shift
  count=$((count + 1))
  echo "== [$count] $name ($(date -u +%H:%M:%S) UTC)"
  if ! "$@"; then
    echo "!! $name failed" >&2
    failed+=("$name")
  fi
}

gbench() {  # NAME: a Google Benchmark program of the build, its JSON as the record
  selected "$1" || return 0
  run_one "$1" "$PY" "${RESULTS[@]}" record "$1" --kind gbench --dir "$DIR" \
    --from "$TMP/$1.json" -- "$BUILD/bin/$1" --benchmark_min_time="${BENCH_MIN_TIME:-0.2}" \
    --benchmark_out="$TMP/$1.json" --benchmark_out_format=json
}

text() {  # NAME SCRIPT ARGS...: a benchmark that prints its tables, the printed text as the record
  local name=$1
  shift
  selected "$name" || return 0
  run_one "$name" "$PY" "${RESULTS[@]}" record "$name" --kind text --dir "$DIR" -- "$PY" "$@"
}

own() {  # NAME SCRIPT ARGS...: a benchmark that writes its record itself (--json)
  local name=$1
  shift
  selected "$name" || return 0
  run_one "$name" "$PY" "$@" --json "$DIR/$name.json"
}

shopt -s nullglob
for b in "$BUILD"/bin/*_benchmark; do
  gbench "$(basename "$b")"
done
B=python/benchmarks
text sng_batch $B/sng_batch.py --poses 10000 --repeats 7
text feature_builder $B/feature_builder.py --repeats 500
own pdm_score $B/pdm_score.py --scenes 200
text model_inference $B/model_inference.py --repeats 50
text runtime_latency $B/runtime_latency.py --iterations 200
text runtime_model_optimize $B/runtime_model_optimize.py --rounds 3 --iterations 300
text world_render $B/world_render.py --repeats 200
text world_generate $B/world_generate.py --scenes 6 --duration 30
text world_expert $B/world_expert.py --scenes-per-kind 2 --duration 30
text closed_loop $B/closed_loop.py --routes 2
own expert_pdms_small $B/expert_pdms.py --data "$TMP/pdms_wd" --details
if [[ "${BENCH:-}" == full ]]; then
  text runtime_soak $B/runtime_soak.py --minutes 10
  text runtime_fuzz $B/runtime_fuzz.py --messages 100000 --stderr "$TMP/fuzz_stderr.txt"
  text model_paper_preset $B/model_paper_preset.py --repeats 1
  text model_training $B/model_training.py --data "$TMP/model_training_data" \
    --out "$TMP/model_training.json"
  if selected closedloop_default; then
    run_one closedloop_default "$PY" "${RESULTS[@]}" record closedloop_default \
      --kind closedloop --dir "$DIR" --from "$TMP/cl/closedloop.json" -- "$PY" -m sng.eval.cli \
      closedloop --planners expert_replay,pdm_closed,constant_velocity --suite default \
      --seed 0 --out "$TMP/cl"
  fi
  if [[ -n "${BENCH_DATA:-}" ]]; then
    own expert_pdms_base200 $B/expert_pdms.py --data "$BENCH_DATA" --splits val,test
    text qa_generate $B/qa_generate.py --data "$BENCH_DATA" --out "$TMP/qa" \
      --json "$TMP/qa_generate.json"
    text qa_validator $B/qa_validator.py --data "$BENCH_DATA" --per-category 2000 \
      --out "$TMP/qa_validator.json"
  else
    echo "== skipped expert_pdms_base200, qa_generate, qa_validator: set BENCH_DATA=DIR"
  fi
else
  text runtime_soak $B/runtime_soak.py --minutes 0.5
  text runtime_fuzz $B/runtime_fuzz.py --messages 10000 --stderr "$TMP/fuzz_stderr.txt"
fi
"$PY" "${RESULTS[@]}" render --dir "$DIR" --out "$PAGE"
if ((${#failed[@]})); then
  echo "failed: ${failed[*]}" >&2
  exit 1
fi
