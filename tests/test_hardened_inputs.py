"""Issue 14 (items 3-8, 10) and issue 16 (items 10, 14): malformed inputs get exit code 2 and a
message naming the file and the field, never a traceback; options fail fast; verdicts say
"unknown" when nothing is proven; time limits hold inside the long steps; closed pipes.

Each case was reproduced before the fix (the issue's adversarial run): the expected message
fragments below are the new behaviour, the comments say what happened before.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import scipy.io

from lmi_codesign import compleib
from lmi_codesign.certify import CertifyOptions, certify_system
from lmi_codesign.cli import EXIT_BROKEN_PIPE, main
from lmi_codesign.io import write_plant
from lmi_codesign.systems import System

AC15 = compleib.load("AC15")
HIFOO = ("A", "B1", "B2", "C1", "C2", "D11", "D12", "D21", "D22")


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("inputs")
    write_plant(AC15, d / "ac15.json")
    K = np.array(json.loads((Path(compleib.__file__).parent / "data" /
                             "ac15_example_controller.json").read_text())["d"])
    (d / "K.json").write_text(json.dumps({"d": K.tolist()}))
    return d


def _hifoo() -> dict:
    return {k: np.asarray(getattr(AC15, k)).tolist() for k in HIFOO}


def _abcd(**sizes) -> dict:
    s = AC15.system
    d = {"A": s.A.tolist(), "B": s.B.tolist(), "C": s.C.tolist(), "D": s.D.tolist(), "nw": 4,
         "nu": 2, "nz": 6, "ny": 3}
    d.update(sizes)
    return d


def _certify(capsys, files, plant_text: str, *extra) -> tuple[int, str]:
    p = files / "plant_case.json"
    p.write_text(plant_text)
    code = main(["certify", str(p), str(files / "K.json"), "--no-certificate", *extra])
    return code, capsys.readouterr().err


def _set(d: dict, key: str, value) -> dict:
    d[key] = (np.asarray(d[key], dtype=float) * 0 + value).tolist()
    return d


BAD_PLANTS = [
    # (case, file text, message fragments); before: the outcome in the comment
    ("B1 entries 1e300", json.dumps(_set(_hifoo(), "B1", 1e300)),
     ["'B1'", "exceeds 1e+150"]),                                     # OverflowError traceback
    ("D11 entries 1e300", json.dumps(_set(_hifoo(), "D11", 1e300)),
     ["'D11'", "exceeds"]),                                           # OverflowError traceback
    ("A times 1e300", json.dumps({**_hifoo(), "A": (AC15.A * 1e300).tolist()}),
     ["'A'", "exceeds"]),                                             # "Singular matrix"
    ("deeply nested", '{"A": ' + "[" * 5000 + "]" * 5000 + "}",
     ["plant_case.json", "nested too deeply"]),                       # RecursionError traceback
    ("nw = []", json.dumps(_abcd(nw=[])), ["'nw'", "expected an integer"]),  # IndexError
    ("nw = 1.7", json.dumps(_abcd(nw=1.7)), ["'nw'", "found 1.7"]),   # truncated to 1
    ("nw = 'abc'", json.dumps(_abcd(nw="abc")), ["'nw'", "str 'abc'"]),  # int() ... np.str_
    ("nw = true", json.dumps(_abcd(nw=True)), ["'nw'", "boolean"]),
    ("boolean D11", json.dumps({**_hifoo(), "D11": [[bool((i + j) % 2) for j in range(4)]
                                                    for i in range(6)]}),
     ["'D11'", "boolean"]),                                           # read as 0/1, certified
    ("ragged A", json.dumps({**_hifoo(), "A": [[1, 2], [3]]}),
     ["'A'", "row 1 has 1 entries, row 0 has 2"]),                    # numpy's ragged text
    ("duplicate key", json.dumps(_hifoo())[:-1] + ', "A": [[0]]}', ["duplicate key 'A'"]),
    ("names not strings", json.dumps({**_hifoo(), "w": [1, 2, 3, 4]}),
     ["'w'", "signal names"]),
    ("discrete time", json.dumps({**_hifoo(), "Ts": 0.1}), ["discrete-time", "Ts = 0.1"]),
    ("discrete, unspecified period", json.dumps({**_hifoo(), "Ts": -1}),
     ["discrete-time", "unspecified"]),
]


@pytest.mark.parametrize("case,text,words", BAD_PLANTS, ids=[c[0] for c in BAD_PLANTS])
def test_malformed_plant_is_bad_input_naming_the_field(capsys, files, case, text, words):
    code, err = _certify(capsys, files, text)
    assert code == 2, err
    assert "bad input" in err and "Traceback" not in err
    for w in words:
        assert w in err, (w, err)


def test_mat_fractional_size_and_logical_arrays(capsys, files, tmp_path):
    from lmi_codesign.errors import InputFormatError
    from lmi_codesign.io import controller_from_dict

    s = AC15.system
    scipy.io.savemat(tmp_path / "p.mat", {"A": s.A, "B": s.B, "C": s.C, "D": s.D, "nw": 4.5,
                                          "nu": 2.0, "nz": 6.0, "ny": 3.0})
    assert main(["certify", str(tmp_path / "p.mat"), str(files / "K.json")]) == 2
    assert "'nw'" in capsys.readouterr().err
    # a boolean array (as a MAT reader may return a MATLAB logical) is not read as 0/1
    with pytest.raises(InputFormatError, match="logical"):
        controller_from_dict({"d": np.ones((2, 3), dtype=bool)}, AC15)


def test_library_never_raises_a_float_overflow():
    # entries below the reader's bound, norm ~ 1e298: float64 cannot carry the certificate (the
    # modal scale squared overflows; the float norm itself now works, its Hamiltonian being
    # formed for G / gamma); before: OverflowError from the Hamiltonian test (gamma^2)
    b = certify_system(System([[-1.0]], [[1e149]], [[1e149]], [[0.0]]))
    assert not b.certified and b.gamma_hi is None and b.stable is None
    assert "floating-point computations failed" in b.reason and "rescale" in b.reason


# ---------------------------------------------------------------------- fail fast
@pytest.mark.parametrize("argv,words", [
    (["tune", "--compleib", "AC15", "--order", "1000000000"], "--order in 0..4"),
    (["tune", "--compleib", "AC15", "--controller-out", "K.txt"], "suffix '.txt'"),
    (["tune", "--compleib", "AC15", "-o", "R.mat"], "expected a .json file"),
    (["tune", "--compleib", "AC15", "--controller-out", "/no/such/dir/K.mat"], "does not exist"),
    (["tune", "--compleib", "AC15", "--starts", "100000000"], "--starts in 1..10000"),
    (["tune", "--compleib", "AC15", "--executor", "cluster"], "executor"),
    (["tune", "--compleib", "AC15", "--time-limit", "inf"], "--time-limit"),
    (["model", "elmo", "--segments", "100000"], "--segments in 1..50"),
    (["model", "elmo", "--damping", "nan"], "--damping"),
    (["model", "elmo", "--export", "plant.txt"], "suffix '.txt'"),
    (["certify", "--example", "-o", "cert.txt"], "suffix '.txt'"),
    (["certify", "--example", "--target-rtol", "0"], "--target-rtol"),
    (["certify", "--example", "--time-limit", "-1"], "--time-limit"),
    (["certify", "--compleib", "AC15"], "CONTROLLER"),
])
def test_options_fail_fast(capsys, argv, words):
    """Each is refused before any work (before: tune --order 1e9 and model --segments 1e5 ran
    for minutes; --controller-out K.txt was refused only after the whole tuning run)."""
    t0 = time.process_time()
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2 and words in err, err
    assert "start 1" not in err                     # no tuning start ran
    assert time.process_time() - t0 < 5.0           # not minutes of work (CPU seconds)


def test_model_strategy_choices_match_the_model():
    from lmi_codesign.cli.model import STRATEGY_CHOICES
    from lmi_codesign.models.elmo import STRATEGIES

    assert tuple(STRATEGY_CHOICES) == tuple(STRATEGIES)


def test_model_damping_default_is_the_configurations():
    from lmi_codesign.cli.model import DEFAULT_DAMPING
    from lmi_codesign.models.elmo_config import ElmoConfig

    assert DEFAULT_DAMPING == ElmoConfig().damping


def test_certify_compleib_form(capsys, files, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["certify", "--compleib", "AC15", str(files / "K.json"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["certified"] and out["plant"] == "built-in COMPleib AC15"
    assert main(["verify", out["certificate"], "--plant", str(files / "ac15.json")]) == 0


# ---------------------------------------------------------------------- verdicts
def _jordan_loop(n: int = 8, blocks: int = 1) -> dict:
    """An exactly stable defective loop: ``blocks`` Jordan blocks ``J = -2^-10 I + N`` of size
    ``n`` (nilpotent ``N``) under an integer unimodular similarity ``T`` (``T`` and ``T^{-1}``
    integer, so ``A = T J T^{-1}`` is exact in float64). Floating point spreads the n-fold
    eigenvalue by ~(1e-16)^(1/n) around -1e-3, into the right half plane."""
    N = n * blocks
    J = -2.0 ** -10 * np.eye(N)
    for b in range(blocks):
        J[b * n:(b + 1) * n, b * n:(b + 1) * n] += np.diag(np.ones(n - 1), 1)
    L = np.eye(N) + np.tril(np.ones((N, N)), -1) * (np.arange(N)[:, None] % 2)
    L = np.where(np.abs(np.arange(N)[:, None] - np.arange(N)[None, :]) <= 2, L, np.eye(N))
    U = np.eye(N) + np.triu(np.ones((N, N)), 1) * (np.arange(N)[None, :] % 3 == 1)
    U = np.where(np.abs(np.arange(N)[:, None] - np.arange(N)[None, :]) <= 2, U, np.eye(N))
    T = L @ U
    Ti = np.rint(np.linalg.inv(T))
    assert np.array_equal(T @ Ti, np.eye(N))
    A = T @ J @ Ti
    assert np.array_equal(A @ T, T @ J)            # exact in float64
    assert np.max(np.linalg.eigvals(A).real) > 0    # floating point calls it unstable
    return {"A": A.tolist(), "B1": np.ones((N, 1)).tolist(), "B2": np.eye(N)[:, :1].tolist(),
            "C1": np.ones((1, N)).tolist(), "C2": np.eye(N)[:1].tolist(), "D11": [[0.0]],
            "D12": [[0.0]], "D21": [[0.0]]}


def _certify_json(capsys, tmp_path, plant: dict) -> tuple[int, dict]:
    (tmp_path / "p.json").write_text(json.dumps(plant))
    (tmp_path / "k.json").write_text(json.dumps({"d": [[0.0]]}))
    code = main(["certify", str(tmp_path / "p.json"), str(tmp_path / "k.json"), "--json",
                 "--no-certificate"])
    return code, json.loads(capsys.readouterr().out)


def test_stable_defective_loop_is_proven_stable_not_unstable(capsys, tmp_path):
    # before: "stable": false ("unstable or on the stability boundary") for a stable loop;
    # the exact Routh-Hurwitz criterion proves it stable (no bound: no float estimate)
    code, out = _certify_json(capsys, tmp_path, _jordan_loop())
    assert code == 1 and out["certified"] is False
    assert out["stable"] is True and out["stability_proof"] == "Routh-Hurwitz (exact)"


def test_stability_unknown_when_not_proven_either_way(capsys, tmp_path):
    # 64 states: above the exact criterion's size, and the eigenvalue enclosures cannot
    # isolate eight-fold eigenvalues -- neither proven: null, not false
    code, out = _certify_json(capsys, tmp_path, _jordan_loop(8, 8))
    assert code == 1 and out["certified"] is False
    assert out["stable"] is None and "stability unknown" in out["reason"]
    assert out["stability_proof"] == "none"


def test_marginal_loop_message_has_no_negative_zero():
    # an undamped oscillator: floating point gives spectral abscissa -0.0 (printed "-0 >= 0")
    b = certify_system(System([[0.0, 1.0], [-1.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]],
                              [[0.0]]))
    assert not b.certified and "-0" not in b.reason
    # eigenvalues +-j exactly: not Hurwitz, decided exactly
    assert b.stable is False and b.stability_proof == "Routh-Hurwitz (exact)"


def test_discrete_compleib_problems_are_refused():
    assert "REA4" in compleib.discrete_names() and "REA4" not in compleib.names()
    with pytest.raises(Exception, match="discrete-time"):
        compleib.load("REA4")
    assert len(compleib.names()) == 34 and len(compleib.discrete_names()) == 2


def test_compare_refuses_a_nan_reported_gamma(capsys, tmp_path, files):
    K = json.loads((files / "K.json").read_text())["d"]
    scipy.io.savemat(tmp_path / "nan.mat", {"d": np.array(K), "gamma": np.nan})
    assert main(["compare", "--compleib", "AC15", "--no-gap", str(tmp_path / "nan.mat")]) == 2
    assert "positive number" in capsys.readouterr().err     # before: exit 0, row ignored


def test_tune_json_best_start_is_the_progress_number(capsys):
    code = main(["tune", "--compleib", "HE1", "--starts", "3", "--seed", "2", "--method",
                 "nonsmooth", "--json", "--max-iter", "15"])
    cap = capsys.readouterr()
    d = json.loads(cap.out)
    assert code in (0, 1) and d["best_start"] in (1, 2, 3)
    # the progress lines number the starts from 1 ("start 2/2: gamma = ..."): same number
    gammas = {}
    for ln in cap.err.splitlines():
        if ln.startswith("start ") and "not stabilized" not in ln:
            number = int(ln.split()[1].split("/")[0].rstrip(":"))
            gammas[number] = float(ln.split("gamma = ")[1].split(",")[0].split()[0])
    assert gammas[d["best_start"]] == min(gammas.values()), (d["best_start"], gammas)


# ---------------------------------------------------------------------- time limits
def test_time_limit_is_checked_inside_the_search(monkeypatch):
    """A fake clock that advances 10 s per reading: a 1 s limit is exceeded at the first check
    inside the search, which must stop there -- no further candidate, no (uninterruptible)
    eigenvalue enclosure after the limit -- and say so."""
    from lmi_codesign.certify import bounds, exact

    clock = {"t": 0.0}

    def fake() -> float:
        clock["t"] += 10.0
        return clock["t"]

    called = []
    monkeypatch.setattr(bounds.time, "perf_counter", fake)
    monkeypatch.setattr(exact, "proven_unstable", lambda *a, **k: called.append(1))
    rng = np.random.default_rng(3)
    n = 12
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + 1e-9) * np.eye(n)   # nearly unstable: hard
    b = certify_system(System(A, rng.standard_normal((n, 2)), rng.standard_normal((2, n)),
                              np.zeros((2, 2))), options=CertifyOptions(time_limit=1.0))
    assert b.time_limited and "time limit" in b.reason
    assert b.attempts <= 1 and not called
    if not b.certified:
        assert b.stable is None


@pytest.mark.slow
def test_time_limit_stops_near_the_limit():
    """A 140-state loop the certifier cannot prove: with time_limit = 3 s the run took 12.5 s
    wall (7 s CPU) before the fix, the final eigenvalue enclosure alone ~8 s."""
    rng = np.random.default_rng(0)
    n = 140
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + 1e-7) * np.eye(n)
    s = 10.0 ** rng.uniform(-4, 4, n)
    A = A * s[None, :] / s[:, None]
    sys_ = System(A, rng.standard_normal((n, 3)) / s[:, None],
                  rng.standard_normal((3, n)) * s[None, :], np.zeros((3, 3)))
    t0, c0 = time.perf_counter(), time.process_time()
    b = certify_system(sys_, options=CertifyOptions(time_limit=3.0))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    assert b.time_limited
    # one proof step (a 256-bit bounded-real test at 143 rows, ~0.5 s CPU) past the limit
    assert cpu < 3.0 + 2.5 and b.time_s < 3.0 + 5.0, (wall, cpu, b.time_s)


# ---------------------------------------------------------------------- the CLI process
def _cli(*args: str, **kw) -> subprocess.Popen:
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    return subprocess.Popen([sys.executable, "-m", "lmi_codesign.cli", *args], env=env, **kw)


def test_closed_pipe_is_not_bad_input():
    # before: "bad input: [Errno 32] Broken pipe", exit 2. The reader closes the pipe before
    # the program writes anything, so every write hits a closed pipe.
    p = _cli("model", "elmo", "--json", stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    p.stdout.close()
    err = p.stderr.read().decode()
    assert p.wait(timeout=300) == EXIT_BROKEN_PIPE
    assert err == "", err


def test_help_imports_no_heavy_module():
    code = ("import sys, contextlib, io; import lmi_codesign.cli as c; p = c.build_parser(); "
            "buf = io.StringIO()\n"
            "with contextlib.redirect_stdout(buf):\n"
            "    for argv in (['--help'], ['tune', '--help'], ['elmo', '--help'], "
            "['model', 'elmo', '--help'], ['compare', '--help']):\n"
            "        try:\n            p.parse_args(argv)\n"
            "        except SystemExit:\n            pass\n"
            "print(sorted(m for m in ('numpy', 'scipy', 'cvxpy', 'matplotlib', 'control') "
            "if m in sys.modules))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == "[]", r.stdout[-500:]
