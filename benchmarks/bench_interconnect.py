"""Named interconnection: :mod:`lmi_codesign.systems` against python-control's ``interconnect``.

Usage: ``python benchmarks/bench_interconnect.py [--repeat N] [--out FILE]``. For each closure
(seeded random named MIMO systems with feedthrough, and the ELMO design plant closed with its
structured controller and payload-mass block) the script times our function and
:func:`control.interconnect` (or :func:`control.feedback`) on the same data, CPU seconds by
``time.process_time`` and wall seconds by ``time.perf_counter``, all measured in this run (BLAS
limited to one thread), and prints the mean time per call, the ratio, the largest entry-wise
difference of the closed-loop matrices (states in the same order: ours lists the system's states
then the block's, as python-control lists its subsystems' states) and whether the signal and
state names survive. A last section closes an ill-posed algebraic loop (``I - D_K D_22``
singular) with both libraries. With ``--out`` the table is also written as Markdown.
"""

from __future__ import annotations

import argparse
import time
import warnings
from pathlib import Path
from typing import Callable

import control
import numpy as np
from threadpoolctl import threadpool_limits

from lmi_codesign.errors import DimensionError
from lmi_codesign.systems import System, connect, feedback, series


def random_named(rng: np.random.Generator, n: int, ins: list[str], outs: list[str],
                 name: str, feedthrough: bool = True) -> System:
    """A stable random system with the given signal names (dense ``D`` if ``feedthrough``)."""
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + 1.0) * np.eye(n)
    B = rng.standard_normal((n, len(ins)))
    C = rng.standard_normal((len(outs), n))
    D = 0.3 * rng.standard_normal((len(outs), len(ins))) if feedthrough else np.zeros(
        (len(outs), len(ins)))
    return System(A, B, C, D, ins, outs, [f"x{i}" for i in range(n)], name)


def timed(fn: Callable[[], object], repeat: int) -> tuple[object, float, float]:
    """Return ``fn()`` and its mean CPU and wall seconds per call over ``repeat`` calls."""
    out = fn()
    c0, w0 = time.process_time(), time.perf_counter()
    for _ in range(repeat):
        fn()
    return out, (time.process_time() - c0) / repeat, (time.perf_counter() - w0) / repeat


def max_diff(ours: System, theirs) -> tuple[float, float]:
    """Largest entry-wise difference of (A, B, C, D), signals matched by name if both have them,
    absolute and relative to the largest entry of our matrices.

    python-control's result lists the signals in the order asked for (``inplist``, ``outlist``)
    or the order of the first system (``feedback``), which is our order too.
    """
    ri = (list(range(ours.n_outputs)) if set(theirs.output_labels) != set(ours.outputs)
          else [list(theirs.output_labels).index(o) for o in ours.outputs])
    ci = (list(range(ours.n_inputs)) if set(theirs.input_labels) != set(ours.inputs)
          else [list(theirs.input_labels).index(i) for i in ours.inputs])
    A, B = np.asarray(theirs.A), np.asarray(theirs.B)[:, ci]
    C, D = np.asarray(theirs.C)[ri, :], np.asarray(theirs.D)[np.ix_(ri, ci)]
    pairs = ((ours.A, A), (ours.B, B), (ours.C, C), (ours.D, D))
    diff = max(float(np.max(np.abs(x - y), initial=0.0)) for x, y in pairs)
    scale = max(float(np.max(np.abs(x), initial=0.0)) for x, _ in pairs)
    return diff, diff / scale if scale else diff


def closures(rng: np.random.Generator) -> list[tuple[str, Callable, Callable, str]]:
    """The cases: (label, ours, python-control, which python-control function)."""
    cases = []
    for n, nk in ((4, 2), (20, 4), (60, 6)):
        P = random_named(rng, n, ["w0", "w1", "u0", "u1"], ["z0", "z1", "y0", "y1"], "P")
        K = random_named(rng, nk, ["y0", "y1"], ["u0", "u1"], "K")
        Kp = random_named(rng, nk, ["y0", "y1"], ["u0", "u1"], "K", feedthrough=False)
        Pc, Kc = P.to_control(), K.to_control()
        for what, KK in (("D_K = 0", Kp), ("D_K != 0", K)):
            cases.append((f"connect, random n={n}+{nk}, {what}",
                          lambda P=P, KK=KK: connect(P, KK),
                          lambda Pc=Pc, KKc=KK.to_control(): control.interconnect(
                              [Pc, KKc], inplist=["w0", "w1"], outlist=["z0", "z1"],
                              inputs=["w0", "w1"], outputs=["z0", "z1"]),
                          "interconnect"))
        G = random_named(rng, nk, ["y0", "y1"], ["v0", "v1"], "G")
        Gc = G.to_control()
        cases.append((f"series, random n={n}+{nk}", lambda P=P, G=G: series(P, G),
                      lambda Pc=Pc, Gc=Gc: control.interconnect(
                          [Pc, Gc], inplist=list(P.inputs), outlist=["v0", "v1"],
                          inputs=list(P.inputs), outputs=["v0", "v1"]),
                      "interconnect"))
        S = random_named(rng, n, ["u0", "u1"], ["y0", "y1"], "S")
        Sc = S.to_control()
        cases.append((f"feedback, random n={n}+{nk}", lambda S=S, K=K: feedback(S, K),
                      lambda Sc=Sc, Kc=Kc: control.feedback(Sc, Kc, -1), "feedback"))
    cases += elmo_closures()
    return cases


def elmo_closures() -> list[tuple[str, Callable, Callable, str]]:
    """ELMO: the model's mass LFT, and the strategy I design plant with its controller."""
    from lmi_codesign.elmo.strategies import strategy_config
    from lmi_codesign.models import build_elmo

    model = build_elmo()
    blk = model.parameter.block(model.parameter.to_delta(0.5 * sum(model.config.mass_range)))
    sysc, blkc = model.system.to_control(), blk.to_control()
    cases = [(f"connect, ELMO mass LFT n={model.system.n_states}",
              lambda: connect(model.system, blk),
              _pc_closure(model.system, blk, sysc, blkc), "interconnect")]
    cfg = strategy_config("I", model)
    P = cfg.plant.system
    theta = cfg.structure.initial()
    for what, K in (("PID + mass block", cfg.structure.controller(theta)),
                    ("PID only", cfg.structure.control_part(theta, name="K"))):
        cases.append((f"connect, ELMO plant I + {what} n={P.n_states}+{K.n_states}",
                      lambda K=K: connect(P, K),
                      _pc_closure(P, K, P.to_control(), K.to_control()), "interconnect"))
    return cases


def _pc_closure(sys: System, block: System, sysc, blockc) -> Callable:
    """python-control's closure of ``block`` around ``sys`` with our remaining signals."""
    keep = [i for i in sys.inputs if i not in block.outputs]
    outs = [o for o in sys.outputs if o not in block.inputs]
    return lambda: control.interconnect([sysc, blockc], inplist=keep, outlist=outs,
                                        inputs=keep, outputs=outs)


def names_kept(ours: System, theirs) -> str:
    """Which of our names python-control's result carries (signals; states).

    For ``interconnect`` the signal names are passed again (``inputs=``, ``outputs=``); without
    them it names the signals ``u[i]``, ``y[i]``.
    """
    sig = (set(ours.inputs) == set(theirs.input_labels)
           and set(ours.outputs) == set(theirs.output_labels))
    st = list(ours.states) == list(theirs.state_labels)
    return (f"signals {'yes' if sig else 'no'}; states "
            f"{'same' if st else 'renamed, e.g. ' + repr(theirs.state_labels[-1])}")


def singular_loop() -> list[str]:
    """Close ``u = y`` around ``y = x + u`` (``I - D_K D_22 = 0``) with both libraries."""
    P = System([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 1.0]],
               ["w", "u"], ["z", "y"], ["x"], "P")
    K = System(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[1.0]], ["y"], ["u"],
               (), "K")
    lines = []
    try:
        connect(P, K)
        lines.append("ours: no error (unexpected)")
    except DimensionError as exc:
        lines.append(f"ours: {type(exc).__name__}: {exc}")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            cl = control.interconnect([P.to_control(), K.to_control()], inplist=["w"],
                                      outlist=["z"])
            lines.append(f"python-control: returned a system, D = {np.asarray(cl.D).tolist()}")
        except Exception as exc:   # noqa: BLE001 - reporting whatever python-control raises
            lines.append(f"python-control: {type(exc).__name__}: {exc}")
    return lines


def main() -> None:
    """Run every closure and print (and optionally write) the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=50)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    rng = np.random.default_rng(20261218)
    rows = ["| closure | python-control | ours CPU [ms] | ours wall [ms] | p-c CPU [ms] "
            "| p-c wall [ms] | ratio p-c/ours (CPU) | max abs diff | max rel diff "
            "| names in p-c result |",
            "|---|---|---|---|---|---|---|---|---|---|"]
    with threadpool_limits(1), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for label, ours_fn, pc_fn, which in closures(rng):
            ours, oc, ow = timed(ours_fn, args.repeat)
            try:
                theirs, pc, pw = timed(pc_fn, args.repeat)
            except Exception as exc:   # noqa: BLE001 - the table reports python-control's error
                rows.append(f"| {label} | {which} | {1e3 * oc:.3f} | {1e3 * ow:.3f} | - | - | - "
                            f"| - | - | fails: {type(exc).__name__}: {exc} |")
                continue
            diff = max_diff(ours, theirs)
            rows.append(f"| {label} | {which} | {1e3 * oc:.3f} | {1e3 * ow:.3f} | "
                        f"{1e3 * pc:.3f} | {1e3 * pw:.3f} | {pc / max(oc, 1e-12):.2g} | "
                        f"{diff[0]:.2e} | {diff[1]:.1e} | {names_kept(ours, theirs)} |")
    lines = [f"python-control {control.__version__}, {args.repeat} calls per timing, "
             "one BLAS thread", "", *rows, "", "Ill-posed algebraic loop (I - D_K D_22 = 0):", "",
             *[f"- {s}" for s in singular_loop()]]
    text = "\n".join(lines)
    print(text)
    if args.out is not None:
        args.out.write_text("# Named interconnection: ours against python-control\n\n"
                            + text + "\n")


if __name__ == "__main__":
    main()
