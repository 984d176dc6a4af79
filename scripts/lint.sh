#!/usr/bin/env bash
# The project's lint (`make lint`; tests/test_lint.py runs it in `make test`): ruff with ruff.toml
# over python/ and tests/, clang-format with .clang-format over every tracked C++ file (git
# ls-files: build output is never scanned). Exits non-zero on any finding.
#   scripts/lint.sh          check only
#   scripts/lint.sh --fix    apply ruff's safe fixes and clang-format -i (`make format`)
set -euo pipefail
cd "$(dirname "$0")/.."
RUFF=${RUFF:-.venv/bin/ruff}
CLANG_FORMAT=${CLANG_FORMAT:-clang-format}
fix=0
case "${1:-}" in
  "") ;;
  --fix) fix=1 ;;
  *) echo "usage: scripts/lint.sh [--fix]" >&2; exit 2 ;;
esac
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  mapfile -t cpp < <(git ls-files -- '*.h' '*.hpp' '*.cc' '*.cpp')
else  # a source copy without git: the C++ sources are all under cpp/
  mapfile -t cpp < <(find cpp \( -name '*.h' -o -name '*.hpp' -o -name '*.cc' -o -name '*.cpp' \) | sort)
fi
if ((fix)); then
  "$RUFF" check --fix python tests
  "$CLANG_FORMAT" -i "${cpp[@]}"
else
  status=0
  echo "== ruff check python tests"
  "$RUFF" check python tests || status=1
  echo "== clang-format --dry-run -Werror (${#cpp[@]} C++ files)"
  "$CLANG_FORMAT" --dry-run -Werror "${cpp[@]}" || status=1
  exit $status
fi
