"""Every script in ``examples/`` runs (the documentation lists and includes them).

Each ``examples/*.py`` is run in a subprocess from a temporary working directory, with
``--quick`` when the script accepts it, and must exit 0 (the scripts assert their own results,
e.g. the python-control closed loop equals ours, a forged certificate is rejected). The example
test file ``examples/test_my_design.py`` is run through pytest. A new example is picked up
automatically; scripts slower than a few seconds in quick mode are listed in ``SLOW``.
BLAS is limited to one thread in the subprocesses, as the CLI does (small dense matrices on a
busy 2-core machine were measured ~10x slower with threads).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SCRIPTS = sorted(p for p in EXAMPLES.glob("*.py") if not p.name.startswith("test_"))
TEST_FILES = sorted(EXAMPLES.glob("test_*.py"))
#: Scripts that take more than ~10 s even in quick mode (run by CI's slow job).
SLOW = {"elmo_codesign.py"}


def _env() -> dict[str, str]:
    env = dict(os.environ)
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        env.setdefault(var, "1")
    env["MPLBACKEND"] = "Agg"
    return env


def _run(args: list[str], cwd: Path, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, *args], cwd=cwd, env=_env(), capture_output=True,
                          text=True, timeout=timeout)


def _params():
    for p in SCRIPTS:
        marks = [pytest.mark.slow] if p.name in SLOW else []
        yield pytest.param(p, marks=marks, id=p.stem)


def test_examples_found():
    assert {"python_control_interop.py", "certify_controller.py"} <= {p.name for p in SCRIPTS}
    assert TEST_FILES, "examples/test_my_design.py is missing"


@pytest.mark.parametrize("script", list(_params()))
def test_example_runs(script: Path, tmp_path: Path):
    args = [str(script)]
    text = script.read_text()
    if '"--quick"' in text:
        args.append("--quick")
    if '"--output"' in text:          # never let an example overwrite the package data
        args += ["--output", str(tmp_path / "out.json")]
    res = _run(args, tmp_path)
    assert res.returncode == 0, f"{script.name} failed:\n{res.stdout[-3000:]}\n{res.stderr[-3000:]}"
    assert res.stdout.strip(), f"{script.name} printed nothing"


@pytest.mark.parametrize("test_file", TEST_FILES, ids=[p.stem for p in TEST_FILES])
def test_example_test_file_passes(test_file: Path, tmp_path: Path):
    res = _run(["-m", "pytest", "-q", "-p", "no:cacheprovider", "-m", "", str(test_file)],
               tmp_path)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    assert " passed" in res.stdout and "failed" not in res.stdout


@pytest.mark.slow
def test_ac15_example_controller_reproduces_the_shipped_value(tmp_path: Path):
    # The full run (24 seeded starts) must reach the shipped gain's closed-loop norm. BFGS on a
    # nonsmooth function amplifies last-bit differences (BLAS, the norm's peak search), so the
    # gain itself is not compared entry by entry: two runs on different machines were measured
    # to end at 15.3799 and 15.3665 (0.09 % apart). The shipped gain's recorded estimate is
    # re-evaluated exactly as the script does (deterministic) to 1e-8.
    from importlib import resources

    import numpy as np

    from lmi_codesign import compleib
    from lmi_codesign.norms import hinf_norm
    from lmi_codesign.systems import System

    out = tmp_path / "k.json"
    res = _run([str(EXAMPLES / "ac15_example_controller.py"), "--output", str(out)], tmp_path,
               timeout=900)
    assert res.returncode == 0, res.stderr[-3000:]
    new = json.loads(out.read_text())
    shipped = json.loads(resources.files("lmi_codesign.data")
                         .joinpath("ac15_example_controller.json").read_text())
    ref = shipped["provenance"]["closed_loop_hinf_estimate"]
    # both are local minima from the same seeds; the published HIFOO value is 15.2919
    assert abs(new["provenance"]["closed_loop_hinf_estimate"] - ref) <= 1e-2 * ref
    p = compleib.load("AC15")
    K = np.array(shipped["d"])
    cl = System(p.A + p.B2 @ K @ p.C2, p.B1 + p.B2 @ K @ p.D21, p.C1 + p.D12 @ K @ p.C2,
                p.D11 + p.D12 @ K @ p.D21)
    assert hinf_norm(cl, rtol=1e-10).value == pytest.approx(ref, rel=1e-8)
