"""`make bench` (scripts/bench.sh) writes one record per benchmark through
python/benchmarks/results.py and renders the results page from them: run on one small Google
Benchmark program and one small Python benchmark into a temporary folder (never docs/results)."""

from __future__ import annotations

import json
import os
import re
import shlex
import subprocess
import sys

import pytest
from conftest import BUILD, REPO
from test_cli_help import _parser_of

RESULTS = REPO / "python" / "benchmarks" / "results.py"


def _head() -> str:
    return subprocess.run(["git", "-C", str(REPO), "rev-parse", "HEAD"], check=True,
                          capture_output=True, text=True).stdout.strip()


def _check_meta(meta: dict) -> None:
    assert meta["commit"] == _head()
    assert isinstance(meta["dirty"], bool)
    assert meta["cpus"] == os.cpu_count()
    for key in ("load_before", "load_after", "wall_s"):
        assert isinstance(meta[key], (int, float)) and meta[key] >= 0, (key, meta[key])


def test_bench_writes_a_record_per_benchmark_and_renders_the_page(tmp_path) -> None:
    results, page = tmp_path / "results", tmp_path / "results.md"
    env = {**os.environ, "BENCH_ONLY": "collision_benchmark,sng_batch", "BENCH_MIN_TIME": "0.01",
           "SNG_RESULTS_DIR": str(results), "SNG_RESULTS_PAGE": str(page),
           "SNG_BUILD_DIR": str(BUILD), "PYTHON": sys.executable}
    p = subprocess.run(["bash", str(REPO / "scripts" / "bench.sh")], env=env, capture_output=True,
                       text=True, timeout=300, check=False)
    assert p.returncode == 0, p.stderr[-2000:]
    assert sorted(f.name for f in results.iterdir()) == ["collision_benchmark.json",
                                                         "sng_batch.json"]
    assert re.search(r"== \[1\] collision_benchmark .*\n", p.stdout)   # a line per benchmark
    gbench = json.loads((results / "collision_benchmark.json").read_text())
    assert gbench["kind"] == "gbench" and gbench["data"]["benchmarks"]
    assert "collision_benchmark --benchmark_min_time=0.01" in gbench["meta"]["command"]
    _check_meta(gbench["meta"])
    text = json.loads((results / "sng_batch.json").read_text())
    assert text["kind"] == "text" and "ComputeSngBatch" in text["data"]["stdout"]
    assert "python/benchmarks/sng_batch.py" in text["meta"]["command"]
    _check_meta(text["meta"])
    md = page.read_text()
    assert md.startswith("# Measured results") and "make bench" in md
    assert "## collision_benchmark" in md and "## sng_batch" in md
    assert md.count(f"Commit `{_head()[:10]}`") == 2
    assert "load " in md and "ComputeSngBatch" in md


def test_the_default_run_covers_every_python_benchmark() -> None:
    script = (REPO / "scripts" / "bench.sh").read_text()
    listed = set(re.findall(r"\$B/(\w+)\.py", script))
    present = {p.stem for p in (REPO / "python" / "benchmarks").glob("*.py")} - {"results"}
    assert present == listed, (sorted(present - listed), sorted(listed - present))


def _bench_commands() -> list[tuple[str, str, list[str]]]:
    """(record name, script, arguments) of every Python benchmark line of scripts/bench.sh."""
    script = (REPO / "scripts" / "bench.sh").read_text().replace("\\\n", " ")
    out = []
    for line in script.splitlines():
        if not re.match(r"\s*(text|own) \w+ \$B/", line):
            continue
        words = shlex.split(line.strip().replace("$B/", "python/benchmarks/"))
        if len(words) >= 3 and words[2].endswith(".py"):
            args = [re.sub(r"\$\{?\w+\}?", "X", w) for w in words[3:]]
            out.append((words[1], words[2], args + (["--json", "X"] if words[0] == "own" else [])))
    return out


@pytest.mark.filterwarnings("ignore:.*found in sys.modules:RuntimeWarning")
def test_every_benchmark_command_of_bench_sh_parses() -> None:
    commands = _bench_commands()
    assert len(commands) >= 15, commands
    for name, script, args in commands:
        parser = _parser_of(script, ())
        assert parser is not None, script
        try:
            parser.parse_args(args)
        except SystemExit as e:
            raise AssertionError(f"bench.sh {name}: {script} {shlex.join(args)}") from e


def test_a_text_record_keeps_what_the_command_printed(tmp_path) -> None:
    cmd = [sys.executable, "-c", "print('| case | ms |'); print('| a | 1.5 |')"]
    subprocess.run([sys.executable, str(RESULTS), "record", "tiny", "--kind", "text", "--dir",
                    str(tmp_path), "--", *cmd], check=True, capture_output=True, text=True)
    rec = json.loads((tmp_path / "tiny.json").read_text())
    assert rec["data"] == {"stdout": "| case | ms |\n| a | 1.5 |\n"}
    _check_meta(rec["meta"])
    subprocess.run([sys.executable, str(RESULTS), "render", "--dir", str(tmp_path), "--out",
                    str(tmp_path / "page.md")], check=True, capture_output=True)
    assert "```\n| case | ms |\n| a | 1.5 |\n```" in (tmp_path / "page.md").read_text()


@pytest.mark.parametrize("args,message", [
    (["--kind", "text", "--from", "x.json"], "not allowed for --kind text"),
    (["--kind", "gbench"], "--from is required for --kind gbench"),
])
def test_record_refuses_a_wrong_source(tmp_path, args, message) -> None:
    p = subprocess.run([sys.executable, str(RESULTS), "record", "r", *args, "--dir",
                        str(tmp_path), "--", "true"], capture_output=True, text=True, check=False)
    assert p.returncode == 2 and message in p.stderr, p.stderr
    assert not list(tmp_path.iterdir())


def test_a_failing_command_writes_no_record(tmp_path) -> None:
    p = subprocess.run([sys.executable, str(RESULTS), "record", "r", "--kind", "text", "--dir",
                        str(tmp_path), "--", sys.executable, "-c", "import sys; sys.exit(3)"],
                       capture_output=True, text=True, check=False)
    assert p.returncode != 0 and not list(tmp_path.iterdir())


def test_the_committed_page_is_the_render_of_the_committed_records(tmp_path) -> None:
    subprocess.run([sys.executable, str(RESULTS), "render", "--out", str(tmp_path / "page.md")],
                   check=True, capture_output=True)
    assert (tmp_path / "page.md").read_text() == (REPO / "docs" / "results.md").read_text(), (
        "docs/results.md differs from its records: run python/benchmarks/results.py render")
