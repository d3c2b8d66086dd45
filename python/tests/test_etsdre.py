"""Tests of the Python package etsdre (ctest python.pytest; docs/python.md).

References: scipy.linalg.solve_continuous_are (an independent CARE solver), the scalar game
Riccati equation in closed form, and the command line's own files (summary.json) for the
scenario entry points.
"""

import json
import os
import pathlib
import subprocess

import numpy as np
import pytest
import scipy.linalg

import etsdre

SRC = pathlib.Path(os.environ.get("ETSDRE_SOURCE", pathlib.Path(__file__).resolve().parents[2]))
CLI = os.environ.get("ETSDRE_CLI")
ROV = SRC / "scenarios" / "rov-paper.yaml"


def rng_problem(n, m, q, seed):
    """A random stabilizable problem (A unstable, full-rank B1) for the CAREX-like cases."""
    g = np.random.default_rng(seed)
    A = g.standard_normal((n, n))
    B1 = g.standard_normal((n, m))
    B2 = g.standard_normal((n, q))
    C = g.standard_normal((n, n))
    return A, B1, B2, C.T @ C + np.eye(n), np.eye(m) + 0.1 * np.ones((m, m))


# CAREX (Benner, Laub, Mehrmann 1995) examples 1-2 and random ones of 4-8 states.
CAREX = [
    (np.array([[0.0, 1], [0, 0]]), np.array([[0.0], [1]]), np.diag([1.0, 2]), np.array([[1.0]])),
    (np.array([[4.0, 3], [-4.5, -3.5]]), np.array([[1.0], [-1]]), np.array([[9.0, 6], [6, 4]]),
     np.array([[1.0]])),
] + [rng_problem(n, m, 1, seed)[0:2] + rng_problem(n, m, 1, seed)[3:5]
     for n, m, seed in [(4, 1, 1), (6, 2, 2), (8, 3, 3)]]


def rel(a, b):
    return np.linalg.norm(a - b) / np.linalg.norm(b)


@pytest.mark.parametrize("A,B,Q,R", CAREX)
def test_lqr_care_matches_scipy(A, B, Q, R):
    r = etsdre.care(A, B, None, Q, R)
    X = scipy.linalg.solve_continuous_are(A, B, Q, R)
    assert r.ok and r.status == "ok"
    assert rel(r.P, X) < 1e-9
    assert rel(r.K, np.linalg.solve(R, B.T @ X)) < 1e-9
    # The closed-loop eigenvalues are those of A - B K, all in the open left half-plane.
    eigs = np.sort_complex(np.linalg.eigvals(A - B @ r.K))
    assert np.allclose(np.sort_complex(r.closed_loop_eigs), eigs, rtol=1e-8, atol=1e-10)
    assert r.max_real_closed_loop < 0 and np.all(r.closed_loop_eigs.real < 0)
    # The residual matrix is the equation evaluated at P, and residual_rel its relative norm.
    lin, quad = A.T @ r.P + r.P @ A, r.P @ B @ np.linalg.solve(R, B.T) @ r.P
    scale = np.linalg.norm(Q) + np.linalg.norm(lin) + np.linalg.norm(quad)
    assert np.allclose(r.residual, lin - quad + Q, rtol=0, atol=1e-13 * scale)
    assert r.residual_rel < 1e-12
    assert abs(np.linalg.norm(r.residual) / scale - r.residual_rel) < 1e-13
    P, eigs2, K = r  # python-control's order
    assert P is r.P and K is r.K


@pytest.mark.parametrize("eps", [1e-6, 1e-7])
def test_carex_2_8_near_the_axis_matches_scipy(eps):
    # CAREX 2.8 (Arnold and Laub 1984, Ex. 2): Hamiltonian eigenvalues eps^2 / 2 from the axis.
    A = np.array([[-eps, 1, 0, 0], [-1, -eps, 0, 0], [0, 0, eps, 1], [0, 0, -1, eps]])
    B = np.ones((4, 1))
    Q, R = np.ones((4, 4)), np.eye(1)
    r = etsdre.care(A, B, None, Q, R)
    assert r.ok and r.message.startswith("ok; warning:") and r.axis_margin > 4, r.message
    assert r.residual_rel <= 1e-12
    # Two backward stable solutions agree to about u |A_c| / (2 min |Re lambda(A_c)|), the norm of
    # the inverse closed-loop Lyapunov operator times the rounding (A_c = A - B K, eps^2 / 2 from
    # the axis here): the bound of tests/carex_test.cc, 2e-2 at eps = 1e-6 and above 1 at 1e-7, so
    # it is capped at 1e-2 (measured against scipy: 8.1e-4 and 4.6e-3); the residual and the
    # closed loop's stability above and below are the sharp checks.
    Ac = A - B @ r.K
    sep = 2 * np.min(np.abs(np.linalg.eigvals(Ac).real))
    agree = 100 * np.finfo(float).eps / 2 * np.linalg.norm(Ac) / sep
    assert rel(r.P, scipy.linalg.solve_continuous_are(A, B, Q, R)) < min(agree, 1e-2)
    assert np.all(np.linalg.eigvals(Ac).real < 0)


def test_carex_2_8_on_the_axis_is_refused():
    eps = 1e-8  # eigenvalues 5e-17 from the axis: below the rounding of H's entries
    A = np.array([[-eps, 1, 0, 0], [-1, -eps, 0, 0], [0, 0, eps, 1], [0, 0, -1, eps]])
    r = etsdre.care(A, np.ones((4, 1)), None, np.ones((4, 4)), np.eye(1))
    assert r.status == "imaginary_axis" and not r.axis_margin > 4


@pytest.mark.parametrize("A,B,Q,R", CAREX)
def test_game_tends_to_lqr_as_gamma_grows(A, B, Q, R):
    B2 = np.ones((A.shape[0], 1))
    lqr = scipy.linalg.solve_continuous_are(A, B, Q, R)
    assert rel(etsdre.care(A, B, B2, Q, R, gamma=np.inf).P, lqr) < 1e-9
    # P(gamma) - P_LQR = O(gamma^-2): the error falls by ~100 per decade of gamma.
    errors = [rel(etsdre.care(A, B, B2, Q, R, gamma=g).P, lqr) for g in (1e3, 1e4, 1e5)]
    assert errors[1] < errors[0] / 50 and errors[2] < errors[1] / 50 and errors[2] < 1e-6


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_game_above_gamma_star_matches_scipy(seed):
    A, B1, B2, Q, R = rng_problem(5, 2, 2, seed)
    g = etsdre.gamma_star(A, B1, B2, Q, R, check=True)
    assert g.found and g.solution.ok
    gamma = 1.5 * g.gamma_star
    r = etsdre.care(A, B1, B2, Q, R, gamma=gamma, check=True)
    # The game CARE is the CARE of [B1 B2] with the indefinite weight blkdiag(R, -gamma^2 I).
    X = scipy.linalg.solve_continuous_are(A, np.hstack([B1, B2]), Q,
                                          scipy.linalg.block_diag(R, -gamma**2 * np.eye(2)))
    assert rel(r.P, X) < 1e-8
    assert r.min_eig_P > 0
    assert rel(r.L, B2.T @ X / gamma**2) < 1e-8


def test_scalar_below_gamma_star_closed_form():
    # a x' = x + u + w, q = r = 1: G = 1 - gamma^-2, the stabilizing root
    # P = (a + sqrt(a^2 + G q)) / G, which is < 0 for 1/sqrt(2) < gamma < 1 = gamma*.
    g = etsdre.gamma_star(1.0, 1.0, 1.0, 1.0, 1.0, relative_tolerance=1e-6)
    assert g.found and 1 <= g.gamma_star <= 1 + 1e-6
    for gamma in (0.75, 0.8, 0.95):
        G = 1 - gamma**-2
        closed = (1 + np.sqrt(1 + G)) / G
        r = etsdre.care(1.0, 1.0, 1.0, 1.0, 1.0, gamma=gamma)
        assert r.status == "indefinite" and not r.ok
        assert abs(r.P[0, 0] - closed) < 1e-12 * abs(closed)
        assert r.min_eig_P < 0 and r.max_real_closed_loop < 0  # stabilizing, indefinite
        # scipy returns the same P for the same Hamiltonian without a word.
        X = scipy.linalg.solve_continuous_are([[1.0]], [[1.0, 1.0]], [[1.0]], np.diag([1, -gamma**2]))
        assert abs(X[0, 0] - closed) < 1e-9 * abs(closed)
        with pytest.raises(etsdre.NumericalError, match="no admissible solution: indefinite"):
            etsdre.care(1.0, 1.0, 1.0, 1.0, 1.0, gamma=gamma, check=True)
    # Below 1/sqrt(2) the Hamiltonian has imaginary-axis eigenvalues: no stabilizing solution.
    assert etsdre.care(1.0, 1.0, 1.0, 1.0, 1.0, gamma=0.6).status == "imaginary_axis"


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_below_gamma_star_reported_where_scipy_is_silent(seed):
    A, B1, B2, Q, R = rng_problem(5, 2, 2, seed)
    g = etsdre.gamma_star(A, B1, B2, Q, R, relative_tolerance=1e-6)
    assert g.found
    silent = 0
    for gamma in g.gamma_star * np.array([0.9, 0.97, 0.995]):
        r = etsdre.care(A, B1, B2, Q, R, gamma=gamma)
        assert not r.ok and r.status in ("indefinite", "imaginary_axis")
        try:
            X = scipy.linalg.solve_continuous_are(
                A, np.hstack([B1, B2]), Q, scipy.linalg.block_diag(R, -gamma**2 * np.eye(2)))
        except (np.linalg.LinAlgError, ValueError):
            continue  # scipy noticed (imaginary axis)
        # scipy returned a P without a word: it is indefinite or not stabilizing, as etsdre says.
        silent += 1
        G = B1 @ np.linalg.solve(R, B1.T) - B2 @ B2.T / gamma**2
        indefinite = np.linalg.eigvalsh((X + X.T) / 2).min() < 0
        unstable = np.linalg.eigvals(A - G @ X).real.max() >= 0
        assert indefinite or unstable
        if r.status == "indefinite":
            assert indefinite and rel(r.P, X) < 1e-6
    assert silent >= 1


def test_care_input_errors():
    A, B1, B2, Q, R = rng_problem(3, 1, 1, 4)
    Q[0, 1] += 1
    with pytest.raises(etsdre.InputError, match="care: key 'Q': expected a symmetric matrix") as e:
        etsdre.care(A, B1, B2, Q, R)
    assert e.value.exit_code == 2 and isinstance(e.value, etsdre.Error)
    with pytest.raises(etsdre.InputError, match="unknown key 'tolerances.max_residual'"):
        etsdre.care(A, B1, B2, np.eye(3), R, tolerances={"max_residual": 1e-3})
    with pytest.raises(etsdre.InputError, match="key 'gamma'"):
        etsdre.care(A, B1, B2, np.eye(3), R, gamma=-1)
    with pytest.raises(etsdre.InputError, match="key 'A'"):
        etsdre.care(np.ones((3, 2)), B1, B2, np.eye(3), R)
    with pytest.raises(etsdre.InputError, match="key 'B1': expected a matrix of numbers"):
        etsdre.care(A, B1 * 1j, B2, np.eye(3), R)
    with pytest.raises(etsdre.InputError, match="key 'A'"):
        etsdre.care(np.full((3, 3), np.nan), B1, B2, np.eye(3), R)
    # A tolerance reaches the solver: a residual bound below round-off refuses the solution.
    r = etsdre.care(A, B1, B2, np.eye(3), R, gamma=np.inf, tolerances={"max_residual_rel": 1e-30})
    assert r.status == "residual_too_large"


# ---- scenarios ----


def run_cli(*args):
    assert CLI, "ETSDRE_CLI names the etsdre executable (ctest sets it)"
    return subprocess.run([CLI, *map(str, args)], capture_output=True, text=True)


def without_timing(summary):
    return {k: v for k, v in summary.items() if k not in ("seconds",)}


@pytest.fixture(scope="module")
def cli_rov(tmp_path_factory):
    out = tmp_path_factory.mktemp("rov")
    p = run_cli("simulate", ROV, "--set", "controller.sigma=1", "--out", out / "s1")
    assert p.returncode == 0, p.stderr
    return json.loads((out / "s1" / "summary.json").read_text()), out / "s1"


def test_simulate_matches_cli_summary(cli_rov):
    cli, folder = cli_rov
    r = etsdre.simulate(ROV, {"controller.sigma": 1})
    assert r.status == "ok"
    # r.samples holds the per-sample arrays; the count is summary["samples"].
    assert r.transmissions == cli["transmissions"] and r.summary["samples"] == cli["samples"]
    assert len(r.samples["t"]) == cli["samples"]
    assert r.cost == cli["cost"]  # the same code and inputs: bit for bit
    assert without_timing(r.summary) == without_timing(cli)
    # trajectory.csv holds the same rows at 10 significant digits.
    csv = np.loadtxt(folder / "trajectory.csv", delimiter=",", skiprows=1)
    header = (folder / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert header == r.columns and csv.shape == r.trajectory.shape
    assert np.allclose(csv, r.trajectory, rtol=1e-9, atol=1e-12)
    assert int(r.samples["transmitted"].sum()) == r.transmissions
    z = r.column("z")
    assert abs(z[-1] - r.column("ref_z")[-1]) < 0.1  # tracks the last set-point


def test_dict_and_text_scenarios(cli_rov):
    cli, _ = cli_rov
    # The resolved scenario of summary.json, given back as a dict, runs the same loop.
    r = etsdre.simulate(cli["scenario"])
    assert r.transmissions == cli["transmissions"] and r.cost == cli["cost"]
    text = ROV.read_text()
    t = etsdre.simulate(text, ["controller.sigma=1"])
    assert t.cost == cli["cost"]
    # Overrides as a dict or as the CLI's strings are the same.
    a = etsdre.simulate(ROV, {"controller.trigger": "periodic"})
    b = etsdre.simulate(str(ROV), ["controller.trigger=periodic"])
    assert a.transmissions == b.transmissions == a.summary["samples"] and a.cost == b.cost


def test_scenario_errors_name_file_and_key(tmp_path):
    with pytest.raises(etsdre.InputError, match=r"rov-paper.yaml: key 'controller.sigmaa': unknown key") as e:
        etsdre.simulate(ROV, {"controller.sigmaa": 0.5})
    assert e.value.exit_code == 2
    with pytest.raises(etsdre.InputError, match=r"<dict>: key 'model.name'"):
        etsdre.simulate({"name": "x", "model": {"name": 3.5}})
    with pytest.raises(etsdre.InputError, match="key 'controller.sigma'"):
        etsdre.simulate(ROV, {"controller.sigma": "many"})
    missing = tmp_path / "none.yaml"
    with pytest.raises(etsdre.InputError, match="none.yaml"):
        etsdre.simulate(missing)
    # The CLI's exit 3 case: gamma = 1 has no admissible solution at t = 0.
    sets = {"controller.gamma": 1, "controller.on_infeasible": "fail"}
    with pytest.raises(etsdre.NumericalError, match="no admissible solution .* t = 0 s") as e:
        etsdre.simulate(ROV, sets)
    assert e.value.exit_code == 3 and e.value.result.status == "infeasible"
    p = run_cli("simulate", ROV, "--set", "controller.gamma=1", "--set",
                "controller.on_infeasible=fail", "--out", tmp_path / "g1")
    assert p.returncode == 3
    assert e.value.result.summary["transmissions"] == json.loads(
        (tmp_path / "g1" / "summary.json").read_text())["transmissions"]
    assert etsdre.simulate(ROV, sets, check=False).status == "infeasible"


def test_montecarlo_matches_cli(tmp_path):
    p = run_cli("montecarlo", ROV, "--runs", 4, "--spread", 0.2, "--seed", 3, "--out", tmp_path)
    assert p.returncode == 0, p.stderr
    cli = json.loads((tmp_path / "summary.json").read_text())
    r = etsdre.montecarlo(ROV, runs=4, spread=0.2, seed=3, threads=2)
    cli.pop("plot")
    assert r.summary == cli
    assert r.tracked == int(r.runs["tracked"].sum()) and len(r.trajectories) == 4
    csv = np.genfromtxt(tmp_path / "runs.csv", delimiter=",", names=True, dtype=None, encoding=None)
    assert np.array_equal(csv["transmissions"], r.runs["transmissions"])
    assert np.allclose(csv["mse"], r.runs["mse"], rtol=1e-9)
    assert [str(v) for v in csv["witness"]] == list(r.runs["witness"])
    with pytest.raises(etsdre.InputError, match="'X' is not a parameter of model 'rov'"):
        etsdre.montecarlo(ROV, runs=2, common_factor=[["W", "X"]])
    with pytest.raises(etsdre.InputError, match="runs"):
        etsdre.montecarlo(ROV, runs=0)
    with pytest.raises(etsdre.InputError, match="witness_from: expected last_step, rest or start"):
        etsdre.montecarlo(ROV, runs=2, witness_from="later")


def test_roa_matches_cli(tmp_path):
    cubic = SRC / "scenarios" / "roa" / "cubic.yaml"
    small = {"roa.validation.samples_at_c_star": 50, "roa.validation.samples_per_level": 50,
             "roa.validation.final_samples": 50}
    sets = [f"--set={k}={v}" for k, v in small.items()]
    p = run_cli("roa", cubic, *sets, "--out", tmp_path)
    assert p.returncode == 0, p.stderr
    cli = json.loads((tmp_path / "roa.json").read_text())
    r = etsdre.roa(cubic, small, threads=2)
    assert r.status == cli["status"] == "ok"
    assert r.c_star == cli["c_star"]
    assert r.samples.shape == (50, len(r.coordinates)) and r.converged.shape == (50,)
    with pytest.raises(etsdre.InputError, match="key 'roa.level_set.r_mn'"):
        etsdre.roa(cubic, {"roa.level_set.r_mn": 1}, validate=False)


def test_tune_matches_cli(tmp_path):
    tune = SRC / "scenarios" / "rov-tune.yaml"
    small = {"tune.search.explore": 32, "tune.search.local_evaluations": 10,
             "tune.search.rounds": 1, "tune.front.points": 4, "tune.front.min_rate": 0.3,
             "simulation.t_final": 20,
             "reference": [{"state": "z", "type": "steps", "initial": -1.5,
                            "steps": [{"t": 8, "by": -1}]}]}
    r = etsdre.tune(tune, small, threads=2)
    p = run_cli("tune", tune, *[f"--set={k}={json.dumps(v)}" for k, v in small.items()],
                "--threads", 2, "--out", tmp_path)
    assert p.returncode == 0, p.stderr
    cli = json.loads((tmp_path / "pareto.json").read_text())
    assert [q["label"] for q in cli["front"]] == r.front["label"]
    assert [q["objective"] for q in cli["front"]] == list(r.front["objective"])
    assert r.summary["references"] == cli["references"]
    f = r.front
    assert len(f["label"]) == len(r.front_scenarios) >= 1
    # Non-dominated: no point has both a lower rate and a lower objective than another.
    for i in range(len(f["label"])):
        for j in range(len(f["label"])):
            assert not (f["rate"][j] < f["rate"][i] and f["objective"][j] < f["objective"][i])
    # A front point's scenario, simulated, gives its transmissions (points/*.yaml).
    s = etsdre.simulate(r.front_scenarios[0])
    assert s.transmissions == f["transmissions"][0]
    assert r.front_scenarios[0] == (tmp_path / cli["front"][0]["scenario"]).read_text()
    with pytest.raises(etsdre.InputError, match="key 'tune'"):
        etsdre.tune(ROV)


def test_example_fig3(tmp_path):
    """examples/python/fig3_depth.py runs, writes its PNG and prints the runs it plotted."""
    pytest.importorskip("matplotlib")
    import sys

    out = tmp_path / "fig3.png"
    env = dict(os.environ, MPLBACKEND="Agg", MPLCONFIGDIR=str(tmp_path))
    p = subprocess.run([sys.executable, SRC / "examples" / "python" / "fig3_depth.py", out],
                       capture_output=True, text=True, env=env, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert out.stat().st_size > 10000 and out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    r = etsdre.simulate(ROV, {"controller.sigma": 1})
    assert f"sigma = 1: {r.transmissions:3d} of {r.summary['samples']} samples" in p.stdout


def test_progress_is_called_and_its_exception_propagates():
    cubic = SRC / "scenarios" / "roa" / "cubic.yaml"
    small = {"roa.validation.samples_at_c_star": 50, "roa.validation.samples_per_level": 50,
             "roa.validation.final_samples": 50}
    calls = []
    r = etsdre.roa(cubic, small, threads=2, progress=lambda *a: calls.append(a))
    assert r.status == "ok"
    phases = [c[0] for c in calls]
    assert phases[0] == "level set" and "certificate" in phases and "validation runs" in phases
    assert all(isinstance(p, str) and isinstance(d, int) and isinstance(t, int)
               for p, d, t in calls)
    runs = [(d, t) for p, d, t in calls if p == "validation runs"]
    assert runs[-1][0] == runs[-1][1] > 0  # the last update of a phase is always delivered
    # Rate bound: at most one update per 0.2 s per phase beyond its first and last.
    assert len(calls) < 60, len(calls)
    mc = []
    etsdre.montecarlo(ROV, {"simulation.t_final": 5}, runs=3, threads=2,
                      progress=lambda *a: mc.append(a))
    assert mc and mc[-1] == ("runs", 3, 3)
    assert all(b[1] >= a[1] for a, b in zip(mc, mc[1:]))

    class Stop(Exception):
        pass

    def stop(phase, done, total):
        raise Stop(f"stopped at {phase} {done}/{total}")

    with pytest.raises(Stop, match="stopped at runs"):
        etsdre.montecarlo(ROV, {"simulation.t_final": 5}, runs=2, threads=2, progress=stop)
    with pytest.raises(Stop, match="stopped at level set 0/1"):
        etsdre.roa(cubic, small, validate=False, progress=stop)
    with pytest.raises(etsdre.InputError, match="progress: expected a callable"):
        etsdre.roa(cubic, small, progress=3)
    # The interpreter is usable afterwards (no error left set, GIL released).
    assert etsdre.roa(cubic, small, validate=False).status == "ok"


def test_tune_progress():
    tune = SRC / "scenarios" / "rov-tune.yaml"
    small = {"tune.search.explore": 8, "tune.search.local_evaluations": 4,
             "tune.search.rounds": 1, "tune.front.points": 2, "tune.front.min_rate": 0.3,
             "simulation.t_final": 10}
    calls = []
    etsdre.tune(tune, small, threads=2, check=False, progress=lambda *a: calls.append(a))
    assert calls and all(p.endswith(" evaluations") for p, _, _ in calls)
    assert all(0 <= d for _, d, t in calls)
