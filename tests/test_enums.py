"""Every enumeration value the Python side uses against the .lcm files (the message contract).

Python takes its enums from the LCM types (sng.enums) or from the bound C++ enums (sng.core):
this test parses lcm_types/*.lcm itself and compares both, the name tables built on them, and
scans the package for re-declared constants (`HINT_MERGE = 8`) and int-keyed name tables."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from sng import core, enums
from sng.eval import navigation
from sng.runtime import fuzz

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "python" / "sng"
# sng.qa (SNG-QA, another branch's code) still declares its own copies; listed so that the
# scan covers everything else until it moves onto sng.enums
NOT_YET_SCANNED = ("qa",)
CONST = re.compile(r"^\s*const\s+int(?:8|16|32|64)_t\s+([A-Z][A-Z0-9_]*)\s*=\s*(-?\d+)\s*;",
                   re.M)
PREFIXES = ("ACTION_", "HINT_", "CLASS_", "COMMAND_", "STATUS_", "HEALTH_", "ENCODING_",
            "STATE_")


def lcm_constants() -> dict[str, dict[str, int]]:
    """{type name: {constant: value}} of every .lcm file, read from the file."""
    out = {}
    for path in sorted((ROOT / "lcm_types").glob("*.lcm")):
        out[path.stem] = {name: int(v) for name, v in CONST.findall(path.read_text())}
    return out


def test_the_parser_reads_the_contract() -> None:
    c = lcm_constants()
    assert c["maneuver_t"]["ACTION_ENTER_ROUNDABOUT"] == 8
    assert c["sng_t"]["COMMAND_UNKNOWN"] == 3
    assert len(c["trajectory_t"]) >= 8


@pytest.mark.parametrize("enum", list(enums.FROM_LCM), ids=lambda e: e.__name__)
def test_python_enums_equal_the_lcm_files(enum) -> None:
    lcm_type, prefix = enums.FROM_LCM[enum]
    want = {k[len(prefix):]: v for k, v in lcm_constants()[lcm_type].items()
            if k.startswith(prefix)}
    assert {m.name: int(m) for m in enum} == want


def _camel(name: str) -> str:
    return "k" + "".join(part.capitalize() for part in name.lower().split("_"))


@pytest.mark.parametrize(("cpp_enum", "lcm_type", "prefix"), [
    (core.Action, "maneuver_t", "ACTION_"), (core.Hint, "maneuver_t", "HINT_"),
    (core.Command, "sng_t", "COMMAND_")], ids=["Action", "Hint", "Command"])
def test_bound_cpp_enums_equal_the_lcm_files(cpp_enum, lcm_type, prefix) -> None:
    want = {_camel(k[len(prefix):]): v for k, v in lcm_constants()[lcm_type].items()
            if k.startswith(prefix)}
    assert {name: int(v) for name, v in cpp_enum.__members__.items()} == want


def test_name_tables_cover_every_value() -> None:
    assert set(navigation.ACTION_NAMES) == {int(a) for a in enums.Action}
    assert navigation.ACTION_NAMES[enums.Action.TURN_LEFT] == "turn_left"
    assert set(fuzz.STATUS_NAMES) == set(lcm_constants()["trajectory_t"].values())
    assert enums.names(enums.Hint)[9] == "enter_ramp"


def _int_literal(node: ast.AST) -> bool:
    if isinstance(node, ast.Constant):
        return isinstance(node.value, int) and not isinstance(node.value, bool)
    if isinstance(node, ast.Tuple):
        return bool(node.elts) and all(_int_literal(e) for e in node.elts)
    return (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
            and node.func.id == "range")


def _redeclarations(tree: ast.AST) -> list[tuple[int, str]]:
    found = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Assign):
            continue
        names = [t.id for t in node.targets if isinstance(t, ast.Name)]
        names += [e.id for t in node.targets if isinstance(t, ast.Tuple) for e in t.elts
                  if isinstance(e, ast.Name)]
        if any(n.startswith(PREFIXES) for n in names) and _int_literal(node.value):
            found.append((node.lineno, ", ".join(names)))
        # {1: "none", 2: "straight", ...}: a name table keyed by bare values
        if (isinstance(node.value, ast.Dict) and len(node.value.keys) >= 3
                and all(k is not None and _int_literal(k) for k in node.value.keys)
                and all(isinstance(v, ast.Constant) and isinstance(v.value, str)
                        for v in node.value.values)):
            found.append((node.lineno, ", ".join(names) + " (int-keyed name table)"))
    return found


def test_the_scan_finds_a_redeclaration() -> None:
    tree = ast.parse("HINT_MERGE = 8\nA, CLASS_X = 1, 2\nN = {1: 'a', 2: 'b', 3: 'c'}\n"
                     "ACTION_OK = sng.maneuver_t.ACTION_NONE\n")
    assert [line for line, _ in _redeclarations(tree)] == [1, 2, 3]


def test_no_module_redeclares_an_enum() -> None:
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE)
        if rel.parts[0] in NOT_YET_SCANNED:
            continue
        found += [f"{rel}:{line} {what}" for line, what in _redeclarations(ast.parse(
            path.read_text()))]
    assert found == []
