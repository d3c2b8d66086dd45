"""etsdre from Python: the toolkit's game Riccati solver, gamma* search, closed-loop runs,
Monte Carlo, tuning and region-of-attraction analysis on numpy arrays and scenarios.

Every function calls the C++ toolkit (the compiled module ``etsdre._etsdre``); nothing is
recomputed in Python. The summaries are the JSON the command line writes (``summary.json``,
``pareto.json``, ``roa.json``). Errors are :class:`InputError` (the CLI's exit status 2) and
:class:`NumericalError` (exit status 3), both :class:`Error`. Reference: docs/python.md.

    import etsdre
    r = etsdre.simulate("scenarios/rov-paper.yaml", {"controller.sigma": 1})
    print(r.transmissions, r.cost)        # summary.json's fields
    z = r.column("z")                     # trajectory column, a numpy array
"""

import json
import os

import numpy as np

from ._errors import Error, InputError, NumericalError
from . import _etsdre

__version__ = _etsdre.__version__
__all__ = [
    "care",
    "gamma_star",
    "simulate",
    "montecarlo",
    "tune",
    "roa",
    "CareResult",
    "GammaStarResult",
    "Run",
    "SimulationResult",
    "MonteCarloResult",
    "TuneResult",
    "RoaResult",
    "Error",
    "InputError",
    "NumericalError",
]


# ---- results ----


class _Summary:
    """A result whose summary fields (the file's keys) read as attributes: ``r.cost``."""

    summary = {}

    def __getattr__(self, name):
        summary = self.__dict__.get("summary", {})
        if name in summary:
            return summary[name]
        raise AttributeError(f"{type(self).__name__} has no field '{name}'")

    def __dir__(self):
        return sorted(set(super().__dir__()) | set(self.__dict__.get("summary", {})))


class CareResult:
    """One game Riccati solve: A'P + PA - P (B1 R^-1 B1' - gamma^-2 B2 B2') P + Q = 0.

    Fields: status ("ok", "not_stabilizable", "imaginary_axis", "indefinite",
    "ill_conditioned", "no_convergence", "residual_too_large"), ok, message, P (the solution, or
    the rejected candidate when one was formed, else None), K = R^-1 B1' P (u = -K x),
    L = gamma^-2 B2' P (worst-case disturbance w = L x), closed_loop_eigs (of A - G P),
    residual (the matrix A'P + PA - PGP + Q), residual_rel, min_eig_P, max_real_closed_loop,
    method, gamma, iterations, seconds, fell_back, rcond_u11, axis_margin (NaN unless a
    Hamiltonian eigenvalue was within imaginary_axis_tolerance of the axis).

    Unpacks like python-control's care: ``P, eigs, K = etsdre.care(...)``.
    """

    def __init__(self, d):
        self.__dict__.update(d)
        self.ok = self.status == "ok"

    def __iter__(self):
        return iter((self.P, self.closed_loop_eigs, self.K))

    def __repr__(self):
        return (f"CareResult(status={self.status!r}, gamma={self.gamma}, "
                f"residual_rel={self.residual_rel:.3g}, min_eig_P={self.min_eig_P:.6g})")


class GammaStarResult:
    """gamma*, the smallest gamma with an admissible (stabilizing, P >= 0) solution.

    Fields: found, gamma_star (the admissible end of the final bracket; 0 without a B2 term),
    solves, message, solution (the CareResult at gamma_star, None when not found).
    """

    def __init__(self, d):
        self.__dict__.update(d)
        if self.solution is not None:
            self.solution = CareResult(self.solution)

    def __repr__(self):
        return f"GammaStarResult(found={self.found}, gamma_star={self.gamma_star}, solves={self.solves})"


class Run:
    """The arrays of one closed-loop run.

    trajectory: (rows x columns) array, one row per output instant, named by ``columns``
    (trajectory.csv); samples: dict of per-sample arrays t, eta, transmitted (bool),
    candidates and commands (samples x inputs), gamma_star, and d_hat, integrator_states when
    the controller has them (samples.csv).
    """

    def __init__(self, d):
        self.columns = list(d["columns"])
        self.trajectory = np.asarray(d["trajectory"])
        self.samples = dict(d["samples"])
        self.samples["transmitted"] = np.asarray(self.samples["transmitted"]) != 0

    @property
    def t(self):
        """The output instants (the trajectory's first column)."""
        return self.column("t")

    def column(self, name):
        """One trajectory column by name ("z", "ref_z", "applied_fin_angle", ...)."""
        try:
            return self.trajectory[:, self.columns.index(name)]
        except ValueError:
            raise KeyError(f"no trajectory column '{name}' (columns: {', '.join(self.columns)})")


class SimulationResult(Run, _Summary):
    """``simulate``: the run's arrays (see Run) and ``summary``, the content of summary.json;
    its keys read as attributes (status, message, transmissions, cost, mse, gamma_used, ...)."""

    def __init__(self, d):
        Run.__init__(self, d)
        self.summary = d["summary"]

    def __repr__(self):
        s = self.summary
        return (f"SimulationResult(status={s['status']!r}, transmissions={s['transmissions']}, "
                f"samples={s['samples']}, cost={s['cost']})")


def _table(points):
    """pareto.json points as arrays: label, trigger, status, scenario (lists), the numbers as
    numpy arrays, and every tuned parameter under parameters[name]."""
    keys = ["gamma", "objective", "cost", "cost_design", "mse", "transmissions", "samples",
            "rate", "reduction_percent", "infeasible_samples", "feasible"]
    t = {k: np.array([np.nan if p[k] is None else p[k] for p in points], dtype=float) for k in keys}
    for k in ["label", "trigger", "status", "scenario"]:
        t[k] = [p[k] for p in points]
    names = list(points[0]["parameters"]) if points else []
    t["parameters"] = {
        n: np.array([np.nan if p["parameters"][n] is None else p["parameters"][n] for p in points])
        for n in names
    }
    return t


class MonteCarloResult(_Summary):
    """``montecarlo``: summary (summary.json of the CLI, without "plot"), runs (runs.csv as
    arrays: run, seed, parameter_names, parameters (runs x parameters), mse, cost,
    transmissions, reduction_percent, tracked, infeasible_samples, status, can_hold,
    trim_input, witness, witness_error), trajectories (one array per run, columns ``columns``, a row every 0.1 s) and
    nominal (the Run of the nominal plant)."""

    def __init__(self, d):
        self.summary = d["summary"]
        self.runs = dict(d["runs"])
        self.runs["tracked"] = np.asarray(self.runs["tracked"]) != 0
        for k in ("run", "transmissions", "infeasible_samples"):
            self.runs[k] = np.asarray(self.runs[k]).astype(np.int64)
        self.runs["seed"] = np.array(self.runs["seed"], dtype=np.uint64)
        self.trajectories = [np.asarray(x) for x in d["trajectories"]]
        self.columns = list(d["columns"])
        self.nominal = Run(d["nominal"])

    def __repr__(self):
        s = self.summary
        return f"MonteCarloResult(tracked {s['tracked']} of {s['runs']}, mean_mse={s['mean_mse']})"


class TuneResult(_Summary):
    """``tune``: summary (pareto.json), front and references (its points as arrays, see
    docs/python.md), front_scenarios (the ready-to-run YAML of every front point, points/*.yaml)."""

    def __init__(self, d):
        self.summary = d["summary"]
        self.front = _table(self.summary["front"])
        self.references = _table(self.summary["references"])
        self.front_scenarios = list(d["front_yaml"])

    def __repr__(self):
        return f"TuneResult({len(self.front_scenarios)} front designs, {self.summary['evaluations']} evaluations)"


class RoaResult(_Summary):
    """``roa``: summary (roa.json; c_star, level_set, certificate, validation, ... read as
    attributes), coordinates, samples (the confirmation run's initial states, samples x n),
    converged (bool per sample), failures (every failed initial state seen), boundary (the
    true region's boundary where computable, else 0 rows)."""

    def __init__(self, d):
        self.summary = d["summary"]
        self.coordinates = list(d["coordinates"])
        self.samples = np.asarray(d["samples"])
        self.converged = np.asarray(d["converged"]) != 0
        self.failures = np.asarray(d["failures"])
        self.boundary = np.asarray(d["boundary"])

    def __repr__(self):
        return f"RoaResult(status={self.summary['status']!r}, c_star={self.summary['c_star']})"


# ---- care and gamma* ----


def _matrix(who, key, value, n=None, square=False, column=False):
    """A float matrix from an array-like: a scalar s is s I (square=True, n given), a 1-D
    array of length n is a column when column=True."""
    try:
        if np.iscomplexobj(np.asarray(value)):
            raise TypeError("complex entries")
        a = np.array(value, dtype=float)
    except (TypeError, ValueError) as e:
        raise InputError(f"{who}: key '{key}': expected a matrix of numbers ({e})") from None
    if a.ndim == 0:
        if square and n is not None:
            return a * np.eye(n)
        return a.reshape(1, 1)
    if a.ndim == 1:
        return a.reshape(-1, 1) if column else a.reshape(1, -1)
    if a.ndim != 2:
        raise InputError(f"{who}: key '{key}': expected a matrix (2-D), got {a.ndim} dimensions")
    return a


def _problem(who, A, B1, B2, Q, R):
    A = _matrix(who, "A", A)
    n = A.shape[0]
    B1 = _matrix(who, "B1", B1, column=True)
    B2 = np.zeros((n, 0)) if B2 is None else _matrix(who, "B2", B2, column=True)
    Q = _matrix(who, "Q", Q, n=n, square=True)
    R = _matrix(who, "R", R, n=B1.shape[1], square=True)
    return A, B1, B2, Q, R


def _tolerances(who, tolerances):
    if tolerances is None:
        return {}
    if not isinstance(tolerances, dict):
        raise InputError(f"{who}: tolerances: expected a dict of name: value")
    out = {}
    for k, v in tolerances.items():
        try:
            out[str(k)] = float(v)
        except (TypeError, ValueError):
            raise InputError(f"{who}: tolerances: key '{k}': expected a number, got {v!r}") from None
    return out


def _real(who, key, value):
    try:
        return float(value)
    except (TypeError, ValueError):
        raise InputError(f"{who}: key '{key}': expected a number, got {value!r}") from None


def care(A, B1, B2, Q, R, gamma=np.inf, *, method="schur", P0=None, tolerances=None, check=False):
    """Solves A'P + PA - P (B1 R^-1 B1' - gamma^-2 B2 B2') P + Q = 0 for the stabilizing P
    (synthesis/riccati/game_riccati.h; the same solver as ``etsdre care``).

    B2 may be None (LQR); gamma = inf drops the B2 term (the LQR CARE). Q and R may be scalars
    (q I, r I); B1, B2 may be 1-D (one column). method: "schur" (robust) or "newton"
    (Newton-Kleinman from P0, default 0, Schur fallback). tolerances: dict of the solver's
    acceptance settings (docs/python.md lists them). Returns a CareResult whose status tells
    what the solution is; with check=True a status other than "ok" raises NumericalError.
    """
    A, B1, B2, Q, R = _problem("care", A, B1, B2, Q, R)
    P0 = np.zeros((0, 0)) if P0 is None else _matrix("care", "P0", P0)
    r = CareResult(_etsdre.care(A, B1, B2, Q, R, _real("care", "gamma", gamma), str(method), P0,
                                _tolerances("care", tolerances)))
    if check and not r.ok:
        raise NumericalError(f"care: no admissible solution: {r.status}: {r.message}", r)
    return r


def gamma_star(A, B1, B2, Q, R, *, relative_tolerance=1e-3, gamma_min=1e-6, gamma_max=1e8,
               max_iterations=200, hint=0.0, tolerances=None, check=False):
    """gamma* of the game Riccati equation: bisection in log(gamma) until hi / lo <= 1 +
    relative_tolerance (synthesis/riccati/gamma_star.h); admissible = stabilizing and P >= 0.
    Returns a GammaStarResult (with the solution at gamma*); check=True raises NumericalError
    when no admissible gamma lies in [gamma_min, gamma_max]."""
    A, B1, B2, Q, R = _problem("gamma_star", A, B1, B2, Q, R)
    try:
        iterations = int(max_iterations)
    except (TypeError, ValueError):
        raise InputError(f"gamma_star: max_iterations: expected an integer, got {max_iterations!r}") from None
    g = GammaStarResult(_etsdre.gamma_star(
        A, B1, B2, Q, R, _real("gamma_star", "relative_tolerance", relative_tolerance),
        _real("gamma_star", "gamma_min", gamma_min), _real("gamma_star", "gamma_max", gamma_max),
        iterations, _real("gamma_star", "hint", hint), _tolerances("gamma_star", tolerances)))
    if check and not g.found:
        raise NumericalError(f"gamma_star: no admissible gamma: {g.message}", g)
    return g


# ---- scenarios ----


def _json_default(o):
    if hasattr(o, "tolist"):  # numpy arrays and scalars
        return o.tolist()
    raise TypeError(f"{type(o).__name__} is not a scenario value")


def _overrides(overrides):
    """``--set key=value`` strings from a dict (values: str as given, others as JSON) or a list
    of "key=value" strings."""
    if overrides is None:
        return []
    if isinstance(overrides, dict):
        out = []
        for k, v in overrides.items():
            if isinstance(v, str):
                out.append(f"{k}={v}")
            else:
                try:
                    out.append(f"{k}={json.dumps(v, default=_json_default, allow_nan=False)}")
                except (TypeError, ValueError) as e:
                    raise InputError(f"overrides: key '{k}': expected a number, string, list or "
                                     f"mapping ({e})") from None
        return out
    if isinstance(overrides, str) or not all(isinstance(s, str) for s in overrides):
        raise InputError("overrides: expected a dict {key: value} or a list of 'key=value' strings")
    return list(overrides)


def _scenario(scenario, overrides, source, base_dir):
    """(kind, value, source, sets, base_dir) for the compiled module. A dict becomes JSON text
    (JSON is YAML); a str holding a newline or starting with '{' is YAML text; any other str or
    os.PathLike is a file path."""
    base = os.getcwd() if base_dir is None else os.fspath(base_dir)
    sets = _overrides(overrides)
    if isinstance(scenario, dict):
        try:
            text = json.dumps(scenario, default=_json_default, allow_nan=False)
        except (TypeError, ValueError) as e:
            raise InputError(f"{source or '<dict>'}: expected a scenario of numbers, strings, "
                             f"lists and mappings ({e})") from None
        return "text", text, source or "<dict>", sets, base
    if isinstance(scenario, os.PathLike):
        return "file", os.fspath(scenario), "", sets, base
    if isinstance(scenario, str):
        if "\n" in scenario or scenario.lstrip().startswith("{"):
            return "text", scenario, source or "<yaml>", sets, base
        return "file", scenario, "", sets, base
    raise InputError("scenario: expected a file path, YAML text or a dict, got "
                     f"{type(scenario).__name__}")


def _int(who, key, value):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InputError(f"{who}: {key}: expected an integer, got {value!r}")
    return int(value)


def simulate(scenario, overrides=None, *, check=True, source=None, base_dir=None):
    """One closed-loop run of a scenario, as ``etsdre simulate`` (without writing files).

    scenario: a file path, YAML text or a dict; overrides: {key: value} or ["key=value"] (the
    CLI's --set). Returns a SimulationResult. check=True raises NumericalError (with .result)
    when the run did not end ok (the CLI's exit 3)."""
    r = SimulationResult(_etsdre.simulate(*_scenario(scenario, overrides, source, base_dir)))
    if check and r.summary["status"] != "ok":
        name = r.summary["scenario"].get("name", "")
        raise NumericalError(f"simulate: {name}: {r.summary['status']}: {r.summary['message']}", r)
    return r


def _progress(who, progress):
    if progress is not None and not callable(progress):
        raise InputError(f"{who}: progress: expected a callable progress(phase, done, total) or "
                         f"None, got {type(progress).__name__}")
    return progress


def montecarlo(scenario, overrides=None, *, runs=100, spread=0.5, seed=1, threads=0,
               common_factor=(), witness_runs=16, witness_evaluations=150,
               witness_from="last_step", source=None, base_dir=None, progress=None):
    """Robustness runs, as ``etsdre montecarlo``: the design keeps the nominal parameters, each
    plant draws every parameter uniformly in [(1 - spread) p, (1 + spread) p]; run i uses seed
    SplitMix64(seed + i). common_factor: groups drawn with one factor, e.g. [["W", "B0"]] or
    ["W,B0"]. threads 0: all cores. witness_runs, witness_evaluations: the transient check of
    the holdable misses, as --witness-runs and --witness-evaluations (0 runs: none);
    witness_from: where its search begins, as --witness-from ("last_step", "rest" or "start"). progress:
    progress(phase, done, total) (docs/python.md, "Progress"). Returns a MonteCarloResult."""
    progress = _progress("montecarlo", progress)
    groups = [g if isinstance(g, str) else ",".join(g) for g in common_factor]
    if not 0 <= _int("montecarlo", "seed", seed) < 2**64:
        raise InputError(f"montecarlo: seed: expected an integer in [0, 18446744073709551615], got {seed}")
    return MonteCarloResult(_etsdre.montecarlo(
        *_scenario(scenario, overrides, source, base_dir), _int("montecarlo", "runs", runs),
        _real("montecarlo", "spread", spread), int(seed), _int("montecarlo", "threads", threads),
        groups, _int("montecarlo", "witness_runs", witness_runs),
        _int("montecarlo", "witness_evaluations", witness_evaluations), str(witness_from),
        progress))


def tune(scenario, overrides=None, *, threads=None, check=True, source=None, base_dir=None,
         progress=None):
    """The search of the scenario's tune: section, as ``etsdre tune`` (docs/tuning.md).
    threads None: tune.search.threads; 0: all cores. progress: progress(phase, done, total).
    Returns a TuneResult; check=True raises NumericalError when no design met the constraints
    (the CLI's exit 3)."""
    t = -1 if threads is None else _int("tune", "threads", threads)
    progress = _progress("tune", progress)
    r = TuneResult(_etsdre.tune(*_scenario(scenario, overrides, source, base_dir), t, progress))
    if check and not r.front_scenarios:
        raise NumericalError("tune: no design met the constraints", r)
    return r


def roa(scenario, overrides=None, *, threads=None, validate=True, check=True, source=None,
        base_dir=None, progress=None):
    """Region of attraction, as ``etsdre roa`` (docs/roa.md): c* of the level-set search, the
    interval certificate and (validate=True) the sampled validation of the real loop.
    threads: worker threads of the validation (roa.validation.threads). progress:
    progress(phase, done, total). Returns a RoaResult; check=True raises NumericalError when no
    level set was found (the CLI's exit 3)."""
    progress = _progress("roa", progress)
    sets = _overrides(overrides)
    if threads is not None:
        sets.append(f"roa.validation.threads={_int('roa', 'threads', threads)}")
    if not validate:
        sets.append("roa.validation.enabled=false")
    kind, value, src, _, base = _scenario(scenario, None, source, base_dir)
    r = RoaResult(_etsdre.roa(kind, value, src, sets, base, progress))
    status = r.summary["status"]
    if check and status in ("failed", "no_crossing"):
        where = value if kind == "file" else src
        msg = f"{where}: no level set: {r.summary['message']}"
        if status == "no_crossing":
            msg += ("; c* is bounded only by the domain, not by Vdot (roa.json status "
                    "no_crossing): enlarge roa.level_set.domain or its radius")
        raise NumericalError(msg, r)
    return r
