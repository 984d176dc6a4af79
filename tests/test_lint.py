"""`make lint` (scripts/lint.sh) passes on the repository, so `make test` and CI fail on any ruff
or clang-format finding; and the two configurations check what they claim: ruff.toml's rule set
(pycodestyle, pyflakes, isort, bugbear, pyupgrade) flags a file that breaks each, .clang-format
formats as Google style at 100 columns with left-bound pointers. Both tools are installed by
scripts/setup.sh (ruff pinned in python/requirements.txt, Debian's clang-format): a missing tool
fails here, it does not skip."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import sng

ROOT = sng.REPO_ROOT
RUFF = Path(sys.executable).parent / "ruff"


def _clang_format() -> str:
    exe = shutil.which("clang-format")
    assert exe, "clang-format: not on PATH (scripts/setup.sh installs Debian's clang-format)"
    return exe


def test_the_repository_passes_make_lint() -> None:
    assert RUFF.is_file(), f"ruff: {RUFF} missing (scripts/setup.sh installs it into the venv)"
    p = subprocess.run(["bash", str(ROOT / "scripts" / "lint.sh")], capture_output=True,
                       text=True, timeout=300, check=False,
                       env={"PATH": f"{Path(_clang_format()).parent}:/usr/bin:/bin",
                            "RUFF": str(RUFF)})
    assert p.returncode == 0, f"scripts/lint.sh exit {p.returncode}:\n{p.stdout}\n{p.stderr}"


def test_ruff_config_flags_each_rule_family(tmp_path) -> None:
    bad = tmp_path / "bad.py"
    bad.write_text(
        "import sys\n"
        "import os\n"                            # I001 (unsorted), F401 (unused)
        "from typing import List\n"              # UP035 (deprecated import)
        "\n"
        "\n"
        "def f(x: List[int]) -> int:  \n"       # UP006, W291 (trailing whitespace)
        "    g = lambda: 0\n"                    # E731
        "    for i in range(3):\n"               # B007 (unused loop variable)
        "        pass\n"
        f"    return len(x) + g() + {'1 + ' * 30}1\n"   # E501 (over 100 columns)
        "print(sys.argv)\n")
    p = subprocess.run([str(RUFF), "check", "--config", str(ROOT / "ruff.toml"),
                        "--output-format", "concise", "--no-cache", str(bad)],
                       capture_output=True, text=True, timeout=60, check=False)
    codes = set(re.findall(r": ([A-Z]+[0-9]+) ", p.stdout))
    want = {"I001", "F401", "UP035", "UP006", "W291", "E731", "B007", "E501"}
    assert p.returncode == 1 and want <= codes, (sorted(want - codes), p.stdout, p.stderr)


def test_clang_format_config_is_google_at_100_columns(tmp_path) -> None:
    shutil.copy(ROOT / ".clang-format", tmp_path / ".clang-format")
    src = tmp_path / "a.cc"
    long_call = "Function(" + ", ".join(f"argument_{k}" for k in range(7)) + ");"  # 93 columns
    src.write_text("int *F(int  *a){return *a;}\n"
                   f"void G() {{ {long_call} }}\n")
    p = subprocess.run([_clang_format(), "--style=file", str(src)], capture_output=True,
                       text=True, timeout=60, check=True)
    # Google: 2-space indent; 100 columns keep the indented 93-column call on one line (Google's
    # 80 would break it); pointers bind left
    assert p.stdout == ("int* F(int* a) { return *a; }\n"
                        f"void G() {{\n  {long_call}\n}}\n"), p.stdout
    check = subprocess.run([_clang_format(), "--dry-run", "-Werror", str(src)],
                           capture_output=True, text=True, timeout=60, check=False)
    assert check.returncode != 0, "clang-format --dry-run -Werror passed a misformatted file"
