"""Certified full-order brackets [L, U] on the 34 COMPleib development problems.

For every shipped problem: ``L`` (:func:`lmi_codesign.certify.fullorder.bracket.certified_bracket`:
a Riccati-characterization certificate on regular plants, else a Farkas certificate of the
elimination LMIs, coupled or one-sided), ``L*`` = max(L, the proven
frequency-wise limit of ``benchmarks/results/limits.json``), ``U`` (the certified norm of a
full-order controller: the LMI one, refined by the nonsmooth optimizer from it when that is
smaller, :mod:`lmi_codesign.synthesis.bounds.upper_polish`; ``U (LMI)`` is the unrefined one),
``U / L*``, the CPU and wall times of each, and three checks: the
closed-loop norm of python-control's ``hinfsyn`` controller (taken with
:func:`lmi_codesign.norms.hinf_norm`, not its reported gamma) must not be below ``L*``, and
``U`` is compared with it; ``L*`` must not exceed the certified SOF gamma of ``limits.json``.

    python benchmarks/bench_bracket.py --out benchmarks/results
    python benchmarks/bench_bracket.py --set more --max-states 20 --out benchmarks/results

``--set more``: the other COMPleib problems of ``benchmarks/compleib_sets.py`` (up to
``--max-states``), written to ``bracket_more.md``/``.json``; there the references are our
certified SOF gamma of ``results/sof_compleib.json`` and HIFOO's best stable gain of
``data/hifoo_compleib.json`` (no frequency-wise limit: ``L* = L``), and ``L`` must not exceed
either.

BLAS is limited to one thread, set before numpy is imported.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

import sys  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import compleib_sets  # noqa: E402
from lmi_codesign.certify.fullorder.bracket import certified_bracket  # noqa: E402
from lmi_codesign.norms import hinf_norm  # noqa: E402
from lmi_codesign.synthesis.bounds.upper_polish import polished_bracket  # noqa: E402
from lmi_codesign.systems import System  # noqa: E402

HERE = Path(__file__).resolve().parent


def _fmt(x, d=7):
    return "-" if x is None else (f"{x:.{d}g}" if math.isfinite(x) else "inf")


#: CPU-seconds limit of one hinfsyn run (slycot can loop on singular problems); a CPU limit,
#: not a wall-clock one, so that the load of the machine does not decide which runs finish.
HINFSYN_CPU_S = 10
#: Wall-clock safety stop of one hinfsyn run [s] (reported as "timeout").
HINFSYN_WALL_S = 600


def _hinfsyn_norm(plant):
    """:func:`_hinfsyn_child` in a child process limited to :data:`HINFSYN_CPU_S` CPU seconds."""
    import multiprocessing as mp
    import resource

    def child():
        resource.setrlimit(resource.RLIMIT_CPU, (HINFSYN_CPU_S, HINFSYN_CPU_S + 5))
        q.put(_hinfsyn_child(plant))

    ctx = mp.get_context("fork")
    q = ctx.Queue()
    p = ctx.Process(target=child)
    p.start()
    p.join(HINFSYN_WALL_S)
    if p.is_alive():
        p.kill()
        p.join()
        return None, "timeout"
    try:
        return q.get(timeout=1)
    except Exception:  # noqa: BLE001 -- a crashed child leaves nothing
        return None, ("cpu limit" if p.exitcode in (-24, -9) else f"exit {p.exitcode}")


def _hinfsyn_child(plant):
    """Closed-loop norm of python-control's hinfsyn controller (None if it fails)."""
    try:
        import control
        P = plant.to_control()
        nmeas, ncon = len(plant.y), len(plant.u)
        order = list(plant.w) + list(plant.u)
        outs = list(plant.z) + list(plant.y)
        ss = control.ss(P.A, P.B[:, [P.input_labels.index(s) for s in order]],
                        P.C[[P.output_labels.index(s) for s in outs]],
                        P.D[[P.output_labels.index(s) for s in outs]][
                            :, [P.input_labels.index(s) for s in order]])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            K, _, _, _ = control.hinfsyn(ss, nmeas, ncon)
        Ks = System(K.A, K.B, K.C, K.D, inputs=list(plant.y), outputs=list(plant.u),
                    name="hinfsyn")
        cl = plant.closed_loop(Ks)
        if cl.A.size and max(ev.real for ev in __import__("numpy").linalg.eigvals(cl.A)) >= 0:
            return None, "unstable"
        return hinf_norm(cl).value, "ok"
    except Exception as exc:  # noqa: BLE001 -- any failure of the reference is reported
        return None, type(exc).__name__


def _row(name, lim):
    plant = compleib_sets.load(name)
    c0, t0 = time.process_time(), time.perf_counter()
    b0 = certified_bracket(plant)
    b, _ = polished_bracket(plant, b0)
    wall = time.perf_counter() - t0
    ref = lim.get(name, {})
    flim = ref.get("limit") if ref.get("verified") else None
    Lstar = max([v for v in (b.L, flim) if v is not None], default=None)
    hs, hs_why = _hinfsyn_norm(plant)
    sof = ref.get("sof_gamma_hi")
    return {"problem": name, "n": int(plant.A.shape[0]), "L": b.L,
            "mode": b.lower.mode, "limit": flim, "L_star": Lstar,
            "L_by": ("full-order" if b.L is not None and (flim is None or b.L >= flim) else
                     "frequency-wise" if flim is not None else "-"),
            "U_lmi": b0.U, "U": b.U, "ratio": (b.U / Lstar if b.U and Lstar else None),
            "cpu_L": b.time_lower_s, "cpu_U": b.time_upper_s, "wall": wall,
            "hinfsyn": hs, "hinfsyn_status": hs_why,
            "L_le_hinfsyn": None if hs is None or Lstar is None else bool(Lstar <= hs),
            "U_le_hinfsyn": None if hs is None or b.U is None else bool(b.U <= hs),
            "L_le_sof": None if sof is None or Lstar is None else bool(Lstar <= sof),
            "notes": "; ".join(b.notes), "cpu_total": time.process_time() - c0}


def _dev_references() -> dict:
    """``{problem: {limit, verified, sof_gamma_hi}}`` of the development set (limits.json)."""
    return {r["problem"]: r for r in json.loads((HERE / "results" / "limits.json").read_text())}


def _more_references() -> dict:
    """``{problem: {sof_gamma_hi}}``: the smaller of our certified SOF gamma and HIFOO's best
    stable gain (no proven frequency-wise limit here)."""
    from bench_sof import HIFOO_FILE, read_hifoo

    ours = {r["problem"]: r for r in json.loads((HERE / "results" / "sof_compleib.json")
                                                  .read_text())}
    hifoo = read_hifoo(HIFOO_FILE)
    out = {}
    for name in set(ours) | set(hifoo):
        vals = [v for v in ((ours.get(name) or {}).get("gamma_hi")
                            if (ours.get(name) or {}).get("certified") else None,
                            (hifoo.get(name) or {}).get("best")
                            if (hifoo.get(name) or {}).get("stable") else None)
                if v is not None]
        out[name] = {"sof_gamma_hi": min(vals) if vals else None}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=None, help="directory for bracket.md/json")
    ap.add_argument("--problems", nargs="*", default=None)
    ap.add_argument("--set", default="dev", choices=("dev", "more"))
    ap.add_argument("--max-states", type=int, default=compleib_sets.MAX_STATES)
    args = ap.parse_args()
    lim = (_dev_references() if args.set == "dev" else _more_references())
    names = args.problems or compleib_sets.names(args.set, args.max_states)
    rows = []
    head = ("| problem | n | L (full order) | mode | L* | proved by | U (LMI) | U | U/L* | CPU L (s) | CPU U (s) "
            "| wall (s) | hinfsyn norm | L*<=hinfsyn | U<=hinfsyn | L*<=SOF |")
    lines = [head, "|" + "---|" * 16]
    for name in names:
        r = _row(name, lim)
        rows.append(r)
        yn = (lambda v: "-" if v is None else ("yes" if v else "NO"))
        lines.append(f"| {name} | {r['n']} | {_fmt(r['L'])} | {r['mode'] or '-'} | "
                     f"{_fmt(r['L_star'])} | {r['L_by']} | {_fmt(r['U_lmi'])} | {_fmt(r['U'])} | "
                     f"{_fmt(r['ratio'], 5)} | {r['cpu_L']:.2f} | {r['cpu_U']:.2f} | "
                     f"{r['wall']:.2f} | {_fmt(r['hinfsyn'])} | {yn(r['L_le_hinfsyn'])} | "
                     f"{yn(r['U_le_hinfsyn'])} | {yn(r['L_le_sof'])} |")
        print(lines[-1], flush=True)
    nL = sum(r["L"] is not None for r in rows)
    nU = sum(r["U"] is not None for r in rows)
    tight = sum(1 for r in rows if r["ratio"] is not None and r["ratio"] <= 1.001)
    bad = [r["problem"] for r in rows if r["L_le_hinfsyn"] is False or r["L_le_sof"] is False]
    summary = (f"\n{len(rows)} problems; L (full order) proven on {nL}, U on {nU}; U/L* <= 1.001 on "
               f"{tight}; L* above a reference (must be none): {bad or 'none'}; total CPU "
               f"{sum(r['cpu_total'] for r in rows):.1f} s.")
    print(summary)
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        intro = ("# Certified full-order brackets on the COMPleib development set\n\n"
                 "L: certified full-order lower bound (mode riccati = a failing condition of the "
                 "Riccati characterization, regular plants; else a Farkas certificate of the "
                 "elimination LMIs: mode full = coupled, R/S = one-sided relaxation); "
                 "L* = max(L, proven frequency-wise limit of limits.json); U: certified "
                 "closed-loop norm of a full-order controller (U (LMI): built from the primal LMIs; "
                 "U: the smaller of it and its refinement by the nonsmooth optimizer); hinfsyn norm: closed-loop norm "
                 "of python-control's hinfsyn controller (lmi_codesign.norms); SOF: certified "
                 "gamma_hi of limits.json. CPU per bound, one run, BLAS 1 thread.\n\n")
        stem = "bracket" if args.set == "dev" else "bracket_more"
        if args.set == "more":
            intro = intro.replace("on the COMPleib development set", "on the other COMPleib "
                                  f"problems (n <= {args.max_states})").replace(
                "SOF: certified gamma_hi of limits.json", "SOF: the smaller of our certified "
                "gamma_hi (results/sof_compleib.json) and HIFOO's best stable gain "
                "(data/hifoo_compleib.json); no frequency-wise limit (L* = L)")
        (args.out / f"{stem}.md").write_text(intro + "\n".join(lines) + "\n" + summary + "\n")
        (args.out / f"{stem}.json").write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()
