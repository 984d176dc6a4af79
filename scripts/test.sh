#!/usr/bin/env bash
# All tests: C++ (ctest) then Python (pytest). Set-up and build are `make test`'s first step.
# Extra arguments go to pytest (e.g. scripts/test.sh -k contract).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${SNG_BUILD_DIR:-$PWD/build}
echo "== C++ tests (ctest)"
ctest --test-dir "$BUILD" --output-on-failure -j "$(nproc)" --timeout 300
echo "== Python tests (pytest)"
.venv/bin/python -m pytest -m "not slow" "$@"
