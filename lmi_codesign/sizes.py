"""Upper bounds of every size and count the package accepts from a user, each defined once.

A count typed by mistake (``--grid 1000000000``, ``--workers 100000``) or a plant far larger
than the algorithms can handle must be refused before any work starts, not discovered after
hours. The command-line program checks its options against these bounds before it reads a
file or builds a model, and the library's option classes (:class:`lmi_codesign.elmo.options.
CodesignOptions`, :class:`lmi_codesign.certify.limits.prove.LimitOptions`,
:class:`lmi_codesign.parallel.ExecutorSpec`, ...) refuse the same values with an
:class:`~lmi_codesign.errors.InputFormatError` or a :class:`~lmi_codesign.errors.
StructureError`, so that both interfaces agree.

The bounds are far above what any run of this package needs (each comment says why the value
was chosen); they are sanity bounds, not tuning. Timings quoted were measured on one core of
the project's 2-core test machine (OpenBLAS with one thread).

This module imports nothing, so that the command-line parser can use it without loading numpy.
"""

from __future__ import annotations

__all__ = [
    "MAX_PLANT_STATES",
    "MAX_LOOP_STATES",
    "MAX_TUNE_STATES",
    "MAX_PLANT_FILE_BYTES",
    "MAX_GRID_POINTS",
    "MAX_STARTS",
    "MAX_ITER",
    "MAX_ELMO_STARTS",
    "MAX_ELMO_ITER",
    "MAX_WORKERS",
    "MAX_SEGMENTS",
    "MAX_MODES",
    "MAX_MASSES",
    "MAX_SEARCH_MODELS",
    "MAX_DESIGNS",
    "MAX_BRACKET_STATES",
    "MAX_FULL_ORDER_STATES",
    "MAX_CHANNELS",
    "MAX_WEIGHT_ORDER",
]

#: States of a plant read by ``limits``, ``certify`` and ``compare``. Measured on a dense
#: 400-state plant (lightly damped modes under a random orthogonal change of basis): the
#: certified limit of performance took 20 s and the certificate of its open loop 107 s; the
#: cost grows like n^3 (200 states: 4 s and 11 s; a block-diagonal 800-state plant: the limit
#: alone 66 s). The largest model of the package, ELMO with every FE mode kept
#: (``model elmo --modes all``), has 200 states.
MAX_PLANT_STATES = 400

#: States of the closed loop a certificate is computed for (plant plus controller, ``certify``
#: and ``compare``): the certifier works on the loop, so it has the plant's bound (400 states,
#: about 2 minutes).
MAX_LOOP_STATES = MAX_PLANT_STATES

#: States of a plant read by ``tune``. A tuning run evaluates the closed-loop H-infinity norm
#: and its gradient a few times per iteration for hundreds of iterations per start: one norm of
#: a dense 200-state loop took 0.9 s (a 400-state one 6 s), so a start of a few hundred
#: iterations at this size takes of the order of an hour. 200 states is the untruncated ELMO
#: model.
MAX_TUNE_STATES = 200

#: Size of a plant, controller or design file read by the command-line program [bytes]. A
#: dense 400-state plant as :func:`lmi_codesign.io.write_plant` writes it (JSON, 17 digits) is
#: 3.7 MB, twice that leaves room for the LFR form's extra blocks. Parsing JSON costs about
#: 0.05 s per MB here, so a larger file is refused before it is parsed (a dense 1500-state
#: plant is 51 MB: 2.6 s to parse, 8 s to read and check); a smaller file with too many states is
#: refused from the size of its ``A`` before its matrices are converted.
MAX_PLANT_FILE_BYTES = 8 * 1024 * 1024

#: Frequencies of the limit-of-performance search grid (``limits --grid``; default 120). Each
#: point costs a few complex solves of the plant's size: 5000 points took 18 s on a 50-state
#: plant (120 points: 1.5 s) and 119 s on a dense 200-state one (120 points: 4 s).
MAX_GRID_POINTS = 5000

#: Random starts of ``tune`` (default 5): ``tune --compleib AC15`` with its 5 starts took 17 s
#: (certificate included), so 1000 starts are about an hour on a small problem.
MAX_STARTS = 1000

#: Iterations of one local run of ``tune`` (default 500): a sanity bound 200 times the
#: default.
MAX_ITER = 100_000

#: Random starts per strategy of the ELMO co-design (``elmo --starts``, default 2): every start
#: runs on every search model; the default run (2 starts per strategy, two search models, the
#: Pareto grid and the certificates) took 13 minutes (README), so 100 starts per strategy are
#: many hours.
MAX_ELMO_STARTS = 100

#: Iterations of one local run of the ELMO co-design (``elmo --max-iter``, default 150; also
#: the bound of the polish and Pareto iterations): a budget 67 times the default, whose run
#: already takes minutes.
MAX_ELMO_ITER = 10_000

#: Local worker processes (``elmo --workers``, :class:`lmi_codesign.parallel.ExecutorSpec`):
#: each worker imports the package (100 MB resident measured after the imports of the ELMO
#: pipeline, before any work); more processes than cores only add memory and start-up time (a
#: cluster is reached through a Dask scheduler instead).
MAX_WORKERS = 64

#: Mast segments of the ELMO model (``model elmo --segments``; the paper's mast has 3). Each
#: segment adds its clamped modes and a TITOP block: 50 segments with 4 modes give 500 states.
MAX_SEGMENTS = 50

#: Clamped modes kept per ELMO mast segment (``--modes``; default 4). The segment's FE model has
#: 33 degrees of freedom (10 elements, 3 per node, plus the patch-end nodes), so every count
#: from 33 up already keeps all of them (``--modes all`` says so).
MAX_MODES = 50

#: Masses of one list of the ELMO run (``--pareto-masses``, ``--limit-masses``,
#: ``--robust-codesign``): 21 masses are a 0.5 kg step over the 60-70 kg design range, and
#: each mass costs a tuning run or a limit computation.
MAX_MASSES = 21

#: Search models of the ELMO co-design (``elmo --search-hz``, default 30,100): every start runs
#: on every model.
MAX_SEARCH_MODELS = 4

#: Designs compared by one ``compare`` run (each is certified, seconds to minutes).
MAX_DESIGNS = 100

#: States of a plant whose certified full-order bracket ``[L, U]``
#: (:func:`lmi_codesign.certify.fullorder.bracket.certified_bracket`) ``limits``, ``compare``
#: and ``tune`` compute by default (``--bracket`` forces it above, ``--no-bracket`` skips it).
#: Measured CPU (benchmarks/bench_bracket_sizes.py, random regular plants): 10 states 2.3 s,
#: 20 states 19.7 s, 30 states 132.6 s (the dual search has about n^2 unknowns); the shipped
#: COMPleib problems of 10-12 states take 2-4 s (AC9 1.8 s, REA3 4.0 s). Above 20 states a
#: default run would spend minutes before answering.
MAX_BRACKET_STATES = 20

#: States of a plant whose float full-order optimum (an estimate, never a bound) ``compare``
#: also prints: the same LMI size as the bracket (10 states took 1.2 s, 20 states 8.5 s, 30
#: states 88 s), so the same bound.
MAX_FULL_ORDER_STATES = MAX_BRACKET_STATES

#: Channels of one ``limits`` run (``--channels``): each adds a convex program to the search.
MAX_CHANNELS = 64

#: Order of a high-pass weight of a structure file (``highpass = {..., order = K}``): each
#: order adds a state to every channel the weight shapes; orders 1-3 are the usual ones.
MAX_WEIGHT_ORDER = 10
