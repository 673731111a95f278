"""Exit codes of the command-line program for each kind of failure (:mod:`lmi_codesign.cli`).

Only the package's named errors that are also ``ValueError`` (and ``OSError`` on files, and the
argument parser's usage errors) are the user's fault: "bad input", exit 2. A built-in
``ValueError``, ``TypeError``, ``IndexError`` or ``KeyError`` escaping a command is a bug of the
package: "internal error", exit 1, the traceback only with ``-v``. A named computational error
or a floating-point failure is exit 1 as well, with its own wording.

The failures are injected by replacing the library function that ``model elmo`` calls (the
command imports it when it runs), so that each kind of exception is raised from inside a real
command, after its own option checks passed.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from lmi_codesign import errors
from lmi_codesign.cli import main


def _raiser(exc: BaseException):
    def build_elmo(**_options):
        raise exc
    return build_elmo


@pytest.mark.parametrize("exc", [ValueError("operands could not be broadcast together"),
                                 TypeError("unsupported operand type(s)"),
                                 IndexError("index 7 is out of bounds for axis 0 with size 7"),
                                 KeyError("u3")],
                         ids=lambda e: type(e).__name__)
def test_a_stray_builtin_error_is_an_internal_error_not_bad_input(monkeypatch, capsys, exc):
    import lmi_codesign.models.elmo as elmo

    monkeypatch.setattr(elmo, "build_elmo", _raiser(exc))
    code = main(["model", "elmo"])
    err = capsys.readouterr().err
    assert code == 1, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"lmi-codesign model: internal error "
                               f"({type(exc).__name__}): "), err
    assert str(exc) in lines[0] and "please report; -v shows the traceback" in lines[0], err
    assert "bad input" not in err and "Traceback" not in err


@pytest.mark.parametrize("exc, code, words", [
    (errors.InputFormatError("expected a .json plant, found 'x.txt'"), 2, "bad input: expected"),
    (errors.OptionError("expected rtol > 0, found -1"), 2, "bad input: expected rtol"),
    (errors.DimensionError("expected B of 3 rows, found 4"), 2, "bad input: expected B"),
    (errors.InternalError("LyapunovBlock: 3 variables for 2 + 2 coefficients"), 1,
     "error: LyapunovBlock"),
    (errors.SolverError("modal route: eigen-decomposition failed"), 1, "error: modal route"),
    (np.linalg.LinAlgError("SVD did not converge"), 1,
     "error: numerical failure (LinAlgError): SVD"),
    (ZeroDivisionError("float division by zero"), 1, "error: numerical failure"),
    (FileNotFoundError(2, "No such file or directory"), 2, "bad input: "),
], ids=lambda v: type(v).__name__ if isinstance(v, BaseException) else None)
def test_named_errors_keep_their_exit_codes(monkeypatch, capsys, exc, code, words):
    import lmi_codesign.models.elmo as elmo

    monkeypatch.setattr(elmo, "build_elmo", _raiser(exc))
    got = main(["model", "elmo"])
    err = capsys.readouterr().err
    assert got == code, err
    assert err.startswith(f"lmi-codesign model: {words}"), err
    assert "internal error" not in err


@pytest.mark.parametrize("argv, words", [
    (["model", "elmo", "--damping", "1.5"], "expected --damping in [0, 1)"),
    (["limits", "--compleib", "AC15", "--grid", "1"], "expected --grid in 2.."),
    (["certify", "--compleib", "AC15"], "needs the CONTROLLER file"),
    (["tune", "--compleib", "AC15", "--starts", "0"], "expected --starts in 1.."),
])
def test_bad_options_are_still_bad_input(capsys, argv, words):
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2, err
    assert f"lmi-codesign {argv[0]}" in err and "bad input" in err and words in err, err


def test_a_missing_plant_file_is_bad_input(tmp_path, capsys):
    code = main(["limits", str(tmp_path / "missing.json")])
    err = capsys.readouterr().err
    assert code == 2 and "bad input" in err and "missing.json" in err, err


def test_library_checks_raise_the_named_classes():
    """A few of the converted checks: callers' data give ValueError classes, the package's own
    consistency checks a RuntimeError class."""
    from lmi_codesign.certify import CertifyOptions
    from lmi_codesign.synthesis.lmi_path.lyapunov_block import ArrowSchur

    with pytest.raises(errors.OptionError, match="target_rtol"):
        CertifyOptions(target_rtol=-1.0)
    with pytest.raises(errors.InternalError, match="overlap") as info:
        ArrowSchur(5, [np.array([0, 1]), np.array([1, 2])])
    assert isinstance(info.value, RuntimeError) and not isinstance(info.value, ValueError)
    assert issubclass(errors.ArgumentTypeError, TypeError)
    assert issubclass(errors.ArgumentTypeError, errors.OptionError)
    for name in errors.__all__:
        cls = getattr(errors, name)
        assert issubclass(cls, errors.LmiCodesignError), name
        # every named error is either the user's (ValueError) or a failed computation
        assert cls is errors.LmiCodesignError or issubclass(cls, (ValueError, RuntimeError)), name


_INJECT = """
import sys
import lmi_codesign.models.elmo as elmo
def build_elmo(**_options):
    raise ValueError("operands could not be broadcast together")
elmo.build_elmo = build_elmo
from lmi_codesign.cli import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.parametrize("verbose", [False, True])
def test_the_traceback_is_shown_only_with_verbose(verbose):
    argv = (["-v"] if verbose else []) + ["model", "elmo"]
    p = subprocess.run([sys.executable, "-c", _INJECT, *argv], capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 1, p.stderr
    assert "lmi-codesign model: internal error (ValueError): operands" in p.stderr
    if verbose:
        assert "Traceback (most recent call last)" in p.stderr
        assert "in build_elmo" in p.stderr and "ValueError: operands" in p.stderr, p.stderr
    else:
        assert "Traceback" not in p.stderr and len(p.stderr.strip().splitlines()) == 1, p.stderr


@pytest.mark.parametrize("exc, code, words", [
    (errors.StructureError("strategy IV: expected a fixed mass"), 2, "bad input: strategy IV"),
    (errors.SolverError("no stabilizing start"), 1, "error: no stabilizing start"),
    (ValueError("shapes (3,4) and (5,) not aligned"), 1, "internal error (ValueError): shapes"),
], ids=lambda v: type(v).__name__ if isinstance(v, BaseException) else None)
def test_elmo_reports_named_errors_like_every_command(monkeypatch, capsys, exc, code, words):
    """``elmo`` used to report every named error raised during the run as exit 2 (bad input),
    a failed computation included; it now goes through the common handler."""
    import lmi_codesign.cli.elmo as cli_elmo

    def run_elmo(_args):
        raise exc
    monkeypatch.setattr(cli_elmo, "run_elmo", run_elmo)
    got = main(["elmo", "--quick"])
    err = capsys.readouterr().err
    assert got == code, err
    assert err.startswith(f"lmi-codesign elmo: {words}"), err
