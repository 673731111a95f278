"""Sphinx configuration for the lmi_codesign documentation (built with -W in CI)."""

from __future__ import annotations

import contextlib
import io
import os
import sys

sys.path.insert(0, os.path.abspath(".."))

project = "lmi_codesign"
author = "lmi_codesign developers"
copyright = "2026, lmi_codesign developers"

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
]
napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_rtype = False
autodoc_member_order = "bysource"
autodoc_typehints = "none"
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": True}
autosummary_generate = False
suppress_warnings = ["ref.python", "docutils", "autodoc.import_object"]
nitpicky = False
html_theme = "alabaster"
exclude_patterns = ["_build", "_generated_help"]
templates_path: list[str] = []


def _write_cli_reference() -> None:
    """Write docs/cli_help.inc from the real argparse parsers (never stale)."""
    from lmi_codesign.cli import COMMANDS, build_parser

    parser = build_parser()
    out = ["Generated from ``lmi-codesign <command> --help``.", ""]
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    for name in COMMANDS:
        if name not in sub.choices:
            continue
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            sub.choices[name].print_help()
        out += [f"``{name}``", "-" * (len(name) + 4), "", ".. code-block:: text", ""]
        out += ["   " + line for line in buf.getvalue().splitlines()] + [""]
    with open(os.path.join(os.path.dirname(__file__), "cli_help.inc"), "w") as fh:
        fh.write("\n".join(out))


_write_cli_reference()
