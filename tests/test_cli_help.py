"""Every program answers --help with exit 0 on stdout, and every option says what it does:
sng-world, sng-eval and sng-qa (their parsers walked option by option), the scripts of python/,
python/benchmarks/ and python/analyses/ and the package's other argparse programs (their parsers
taken from parse_args), lcm_echo and the C++ benchmarks (sng_planner has its own test in
test_runtime_input_guard.py); sng.cli.run turns a ValueError into one 'PROG: error: ...' line and
exit 2."""

from __future__ import annotations

import argparse
import re
import runpy
import subprocess
import sys

import pytest
from conftest import binary

import sng
from sng import cli
from sng.eval import cli as eval_cli
from sng.qa import cli as qa_cli
from sng.world import cli as world_cli

PROGRAMS = {"sng-world": world_cli, "sng-eval": eval_cli, "sng-qa": qa_cli}


def _walk(parser: argparse.ArgumentParser, path: tuple[str, ...] = ()):
    """(subcommand path, parser) of the parser and every subparser below it."""
    yield path, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _walk(sub, (*path, name))


@pytest.mark.parametrize("prog", sorted(PROGRAMS))
def test_every_option_and_subcommand_has_help(prog: str) -> None:
    missing = []
    for path, parser in _walk(PROGRAMS[prog].build_parser()):
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                helped = {a.dest for a in action._choices_actions if a.help}
                missing += [f"{prog} {' '.join(path)} {n} (subcommand)"
                            for n in action.choices if n not in helped]
            elif not isinstance(action, argparse._HelpAction) and not action.help:
                name = "/".join(action.option_strings) or action.dest
                missing.append(f"{prog} {' '.join(path)} {name}")
    assert not missing, missing


@pytest.mark.parametrize("prog", sorted(PROGRAMS))
def test_help_of_every_subcommand_exits_0_on_stdout(prog: str, capsys) -> None:
    paths = [path for path, _ in _walk(PROGRAMS[prog].build_parser())]
    assert len(paths) > 1, "expected subcommands"
    for path in paths:
        with pytest.raises(SystemExit) as exit_info:
            PROGRAMS[prog].main([*path, "--help"])
        out, err = capsys.readouterr()
        assert exit_info.value.code == 0, path
        assert out.startswith(f"usage: {prog}") and err == "", (path, err)


def _parser_running(fn) -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="prog")
    p.add_argument("--x", type=int, default=0, help="a value")
    p.set_defaults(fn=fn)
    return p


def test_run_returns_the_subcommand_status() -> None:
    assert cli.run(_parser_running(lambda a: a.x), ["--x", "3"]) == 3
    assert cli.run(_parser_running(lambda a: 0), []) == 0


def test_run_reports_a_value_error_in_one_line_and_exits_2(capsys) -> None:
    def bad(args):
        raise ValueError("--x: must be positive, got -1")

    assert cli.run(_parser_running(bad), ["--x", "-1"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err == "prog: error: --x: must be positive, got -1\n"


def test_run_keeps_the_traceback_of_a_bug() -> None:
    def bug(args):
        raise KeyError("x")

    with pytest.raises(KeyError):
        cli.run(_parser_running(bug), [])


def test_a_bad_option_exits_2_as_argparse_does(capsys) -> None:
    with pytest.raises(SystemExit) as exit_info:
        world_cli.main(["map", "--kind", "grid", "--out", "x", "--colour"])
    assert exit_info.value.code == 2
    assert "--colour" in capsys.readouterr().err


@pytest.mark.parametrize("name", ["lcm_echo", "collision_benchmark", "pdm_benchmark",
                                  "sng_core_benchmark"])
def test_cpp_programs_answer_help_with_exit_0(name: str) -> None:
    p = subprocess.run([str(binary(name)), "--help"], capture_output=True, text=True,
                       timeout=30, check=False)
    assert p.returncode == 0 and p.stderr == "", (name, p.returncode, p.stderr)
    assert "usage" in p.stdout.lower() or "--benchmark_filter" in p.stdout, p.stdout


def test_lcm_echo_documents_every_option_and_refuses_an_unknown_one() -> None:
    p = subprocess.run([str(binary("lcm_echo")), "--help"], capture_output=True, text=True,
                       timeout=30, check=False)
    usage, _, rest = p.stdout.partition("\n\n")
    used = set(re.findall(r"--[a-z-]+", usage))
    described = {m.group(1) for m in re.finditer(r"^\s+(?:-h, )?(--[a-z-]+)", rest, re.MULTILINE)}
    assert used == {"--url", "--prefix", "--count"}, used
    assert used | {"--help"} <= described, sorted(used - described)
    bad = subprocess.run([str(binary("lcm_echo")), "--colour"], capture_output=True, text=True,
                         timeout=30, check=False)
    assert bad.returncode == 2 and "unknown argument '--colour'" in bad.stderr


# ---- the scripts and the other `python -m` programs: their parsers are built inside main(), so
# parse_args is intercepted to get the parser without running anything ---------------------------

SCRIPTS = sorted(str(p.relative_to(sng.REPO_ROOT)) for folder in ("python", "python/benchmarks",
                                                                  "python/analyses")
                 for p in (sng.REPO_ROOT / folder).glob("*.py"))
# (module, argv before the options): every argparse program of the package besides PROGRAMS
MODULES = [("sng.experiments.cli", ()), ("sng.log.cli", ()), ("sng.training.cli", ()),
           ("sng.training.cli", ("cache",)), ("sng.training.evaluate", ()),
           ("sng.runtime.demo", ()), ("sng.qa.model_eval", ())]
TARGETS = [(s, ()) for s in SCRIPTS] + MODULES
HELP_TARGETS = [pytest.param(t, a, id=" ".join((t, *a))) for t, a in TARGETS]


class _Parsed(Exception):
    def __init__(self, parser: argparse.ArgumentParser) -> None:
        self.parser = parser


def _run(target: str, argv: list[str]) -> None:
    """Run a script (path) or a module as __main__ with argv, its folder first on sys.path."""
    if target.endswith(".py"):
        path = sng.REPO_ROOT / target
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(sys, "argv", [str(path), *argv])
            mp.syspath_prepend(str(path.parent))
            runpy.run_path(str(path), run_name="__main__")
    else:
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(sys, "argv", [target, *argv])
            runpy.run_module(target, run_name="__main__", alter_sys=False)


def _parser_of(target: str, prefix: tuple[str, ...]) -> argparse.ArgumentParser | None:
    def intercept(self, *args, **kwargs):
        raise _Parsed(self)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(argparse.ArgumentParser, "parse_args", intercept)
        mp.setattr(argparse.ArgumentParser, "parse_known_args", intercept)
        try:
            _run(target, list(prefix))
        except _Parsed as parsed:
            return parsed.parser
    return None


def _missing_help(parser: argparse.ArgumentParser, label: str) -> list[str]:
    missing = []
    for path, sub in _walk(parser):
        for action in sub._actions:
            if isinstance(action, argparse._SubParsersAction):
                helped = {a.dest for a in action._choices_actions if a.help}
                missing += [f"{label} {' '.join(path)} {n} (subcommand)"
                            for n in action.choices if n not in helped]
            elif not isinstance(action, argparse._HelpAction) and not action.help:
                name = "/".join(action.option_strings) or action.dest
                missing.append(f"{label} {' '.join(path)} {name}".replace("  ", " "))
    return missing


def test_the_scripts_are_found() -> None:
    for name in ("python/train.py", "python/ship.py", "python/export.py", "python/reproduce.py",
                 "python/benchmarks/results.py", "python/analyses/tracker_comfort.py"):
        assert name in SCRIPTS, name


@pytest.mark.filterwarnings("ignore:.*found in sys.modules:RuntimeWarning")
@pytest.mark.parametrize("target,prefix", HELP_TARGETS)
def test_every_option_of_every_script_and_module_has_help(target: str, prefix) -> None:
    parser = _parser_of(target, prefix)
    assert parser is not None, f"{target}: main() built no argparse parser"
    missing = _missing_help(parser, " ".join((target, *prefix)))
    assert not missing, missing


def test_the_walk_finds_an_option_without_help() -> None:
    p = argparse.ArgumentParser(prog="p")
    p.add_argument("--with", help="documented")
    p.add_argument("--without")
    sub = p.add_subparsers().add_parser("run", help="a subcommand")
    sub.add_argument("path")
    assert _missing_help(p, "p") == ["p --without", "p run path"]


@pytest.mark.filterwarnings("ignore:.*found in sys.modules:RuntimeWarning")
@pytest.mark.parametrize("target,prefix", TARGETS, ids=[" ".join((t, *a)) for t, a in TARGETS])
def test_help_of_every_script_and_module_exits_0_on_stdout(target: str, prefix, capsys) -> None:
    with pytest.raises(SystemExit) as exit_info:
        _run(target, [*prefix, "--help"])
    out, _ = capsys.readouterr()
    assert exit_info.value.code in (0, None), (target, exit_info.value.code)
    assert out.startswith("usage:"), (target, out[:200])
