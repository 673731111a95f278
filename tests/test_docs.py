"""The documentation: builds with warnings as errors, its Python blocks run, it lists the examples.

* ``test_docs_build`` (slow) runs ``sphinx-build -W`` (skipped when Sphinx is not installed);
  it imports every public module for the API reference, so a module that fails to import or a
  docstring with broken markup fails it.
* ``test_python_blocks_run`` (slow) executes the ``.. code-block:: python`` blocks of the
  tutorial, testing, certificate and compare pages, in that order and in one namespace (the
  later pages reuse names the tutorial defines), in a temporary directory.
* ``test_examples_page_lists_every_example`` is fast: a new example must be described.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
EXECUTED_PAGES = ("tutorial.rst", "testing.rst", "certificate.rst", "compare.rst")


def _env() -> dict[str, str]:
    env = dict(os.environ)
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        env.setdefault(var, "1")
    env["MPLBACKEND"] = "Agg"
    return env


def python_blocks(text: str) -> list[str]:
    """The bodies of the ``.. code-block:: python`` directives of an RST text, dedented."""
    lines = text.splitlines()
    blocks, i = [], 0
    while i < len(lines):
        m = re.match(r"^(\s*)\.\. code-block:: python\s*$", lines[i])
        if not m:
            i += 1
            continue
        indent = len(m.group(1))
        i += 1
        while i < len(lines) and (not lines[i].strip()
                                  or lines[i].strip().startswith(":")):
            i += 1                                   # blank lines and directive options
        body = []
        while i < len(lines) and (not lines[i].strip()
                                  or len(lines[i]) - len(lines[i].lstrip()) > indent):
            body.append(lines[i])
            i += 1
        blocks.append(textwrap.dedent("\n".join(body)).strip() + "\n")
    return blocks


def test_block_parser_finds_indented_blocks():
    text = ("Intro\n\n.. code-block:: python\n   :caption: x\n\n   a = 1\n\n   b = a + 1\n"
            "Text\n\n.. code-block:: text\n\n   not python\n\n* item\n\n  .. code-block:: python"
            "\n\n     c = 3\n")
    assert python_blocks(text) == ["a = 1\n\nb = a + 1\n", "c = 3\n"]


def test_examples_page_lists_every_example():
    listed = (DOCS / "examples.rst").read_text()
    scripts = sorted(p.name for p in (ROOT / "examples").glob("*.py"))
    missing = [s for s in scripts if f"``{s}``" not in listed]
    assert not missing, f"docs/examples.rst does not describe {missing}"


def test_every_page_is_in_the_toctree():
    index = (DOCS / "index.rst").read_text()
    pages = sorted(p.stem for p in DOCS.glob("*.rst") if p.stem != "index")
    assert [p for p in pages if not re.search(rf"^\s+{p}\s*$", index, re.M)] == []


@pytest.mark.slow
def test_python_blocks_run(tmp_path: Path):
    code = []
    for page in EXECUTED_PAGES:
        blocks = python_blocks((DOCS / page).read_text())
        assert blocks, f"{page} has no Python block"
        for k, b in enumerate(blocks):
            code.append(f"# ---- {page} block {k + 1}\n{b}")
    script = tmp_path / "doc_blocks.py"
    script.write_text("\n".join(code))
    res = subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=_env(),
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-4000:]


@pytest.mark.slow
def test_docs_build(tmp_path: Path):
    pytest.importorskip("sphinx")
    res = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-E", "-q",
                          "-b", "html", str(DOCS), str(tmp_path / "html")], cwd=ROOT,
                         env=_env(), capture_output=True, text=True, timeout=900)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-6000:]
    for page in ("index", "tutorial", "theory", "certificate", "compare", "cli", "api",
                 "examples", "testing", "install"):
        assert (tmp_path / "html" / f"{page}.html").exists(), page
    api = (tmp_path / "html" / "api.html").read_text()
    for obj in ("lmi_codesign.certify.verify.verify_file", "lmi_codesign.plants.Plant",
                "lmi_codesign.testing.assert_certified"):
        assert f'id="{obj}"' in api, f"{obj} missing from the API reference"
    cli = (tmp_path / "html" / "cli.html").read_text()
    assert "lmi-codesign compare" in cli and "--executor" in cli
