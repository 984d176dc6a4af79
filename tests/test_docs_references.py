"""The repository stands alone: every repository file its code and documentation name
(``docs/definitions.md``, ``cpp/pdm/README.md``, ``python/sng/geometry.py``) exists, and nothing
cites the reference notes kept outside it (``ANCHORS.md``, ``../shared/reference``): the
definitions are in docs/definitions.md, the papers cited by name."""

from __future__ import annotations

import re
import subprocess

import pytest

import sng

ROOT = sng.REPO_ROOT
SUFFIXES = (".py", ".md", ".h", ".cc", ".lcm")
# a path that starts at one of the repository's top folders and names a source or doc file
REFERENCE = re.compile(r"(?<![\w/.])(?:\.\./)*((?:docs|cpp|python|models|lcm_types|scripts|tests)"
                       r"/[A-Za-z0-9_./-]*[A-Za-z0-9_]\.(?:md|h|cc|py|lcm))")
THIS_FILE = "tests/test_docs_references.py"


def _tracked_files() -> list[str]:
    try:
        out = subprocess.run(["git", "-C", str(ROOT), "ls-files", "-co", "--exclude-standard"],
                             capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    return [f for f in out.split() if f.endswith(SUFFIXES) and (ROOT / f).is_file()]


def _exists(ref: str, source: str) -> bool:
    """From the repository root or, for a README naming its own subfolders, from a folder
    above the file that names it."""
    here = (ROOT / source).parent
    return any((base / ref).exists() for base in (ROOT, here, *here.parents))


def test_every_named_repository_file_exists() -> None:
    missing = []
    for f in _tracked_files():
        text = (ROOT / f).read_text(errors="replace")
        missing += [f"{f}: {m.group(1)}" for m in REFERENCE.finditer(text)
                    if not _exists(m.group(1), f)]
    assert not missing, missing


def test_the_reference_scan_finds_paths() -> None:
    found = [m.group(1) for m in REFERENCE.finditer(
        "see docs/definitions.md and ../../cpp/pdm/README.md, not docs/results/*.json")]
    assert found == ["docs/definitions.md", "cpp/pdm/README.md"]
    assert not _exists("docs/" + "no_such_page.md", "python/sng/comfort.py")


def test_definitions_are_cited_from_the_repository() -> None:
    offenders = []
    for f in _tracked_files():
        if f != THIS_FILE:
            text = (ROOT / f).read_text(errors="replace")
            if "ANCHORS" in text or "shared/reference" in text:
                offenders.append(f)
    assert not offenders, offenders
