"""The QP solver behind the controller's limits (`opspace.solve_qp`, Goldfarb–Idnani)
against two independent solvers on 1,200 random problems of the controller's sizes
(7, 9 and 12 variables; 2n to 4n + 12 inequality rows; 0 to 3 equalities), feasible and
infeasible: Clarabel (an interior-point method) and quadprog (Goldfarb–Idnani in
Fortran, the reference implementation of the method)."""

import clarabel
import numpy as np
import pytest
import quadprog
import scipy.sparse as sp

import opspace


def problem(rng: np.random.Generator, n: int, infeasible: bool):
    m = rng.integers(2 * n, 4 * n + 13)
    meq = int(rng.integers(0, 4))
    # H with the condition of a mass matrix (1e2 to 1e4).
    u, _ = np.linalg.qr(rng.normal(size=(n, n)))
    h = u @ np.diag(np.logspace(-2, rng.uniform(0, 2), n)) @ u.T
    c = rng.normal(size=n) * 10
    xf = rng.normal(size=n)
    e_mat = rng.normal(size=(meq, n))
    e = e_mat @ xf
    c_mat = rng.normal(size=(m, n))
    d = c_mat @ xf - rng.uniform(0, 1, size=m)
    if infeasible:
        # Rows whose positive combination contradicts itself: a₁·x ≥ b₁, a₂·x ≥ b₂,
        # −(a₁ + a₂)·x ≥ −(b₁ + b₂) + δ with δ > 0.
        a1, a2 = rng.normal(size=n), rng.normal(size=n)
        b1, b2 = rng.normal(), rng.normal()
        extra = np.array([a1, a2, -(a1 + a2)])
        c_mat = np.vstack([c_mat, extra])
        d = np.concatenate([d, [b1, b2, -(b1 + b2) + rng.uniform(0.1, 1.0)]])
    return h, c, (e_mat, e), (c_mat, d)


def clarabel_solve(h, c, eq, ineq):
    (e_mat, e), (c_mat, d) = eq, ineq
    a = sp.csc_matrix(np.vstack([e_mat, -c_mat]))
    b = np.concatenate([e, -d])
    cones = ([clarabel.ZeroConeT(len(e))] if len(e) else []) + [clarabel.NonnegativeConeT(len(d))]
    s = clarabel.DefaultSettings()
    s.verbose = False
    s.tol_gap_abs = s.tol_gap_rel = s.tol_feas = 1e-10
    sol = clarabel.DefaultSolver(sp.csc_matrix(np.triu(h)), c, a, b, cones, s).solve()
    return sol.status, np.array(sol.x)


@pytest.mark.parametrize("n", [7, 9, 12])
def test_against_clarabel_and_quadprog(n: int) -> None:
    rng = np.random.default_rng(n)
    worst_clarabel = worst_quadprog = 0.0
    counts = {"feasible": 0, "infeasible": 0}
    for trial in range(400):
        infeasible = trial % 4 == 3
        h, c, eq, ineq = problem(rng, n, infeasible)
        status, xc = clarabel_solve(h, c, eq, ineq)
        g = np.hstack([eq[0].T, ineq[0].T])
        try:
            xq = quadprog.solve_qp(h, -c, g, np.concatenate([eq[1], ineq[1]]), len(eq[1]))[0]
        except ValueError:
            xq = None
        if infeasible:
            assert status == clarabel.SolverStatus.PrimalInfeasible, status
            assert xq is None
            with pytest.raises(opspace.InfeasibleError, match="row"):
                opspace.solve_qp(h, c, inequalities=ineq, equalities=eq)
            counts["infeasible"] += 1
            continue
        assert status == clarabel.SolverStatus.Solved, status
        assert xq is not None
        x, active = opspace.solve_qp(h, c, inequalities=ineq, equalities=eq)
        scale = 1.0 + np.abs(xc).max()
        worst_clarabel = max(worst_clarabel, np.abs(x - xc).max() / scale)
        worst_quadprog = max(worst_quadprog, np.abs(x - xq).max() / scale)
        # Feasible, and the active rows are the tight ones.
        assert np.all(ineq[0] @ x - ineq[1] >= -1e-9 * scale)
        if len(eq[1]):
            assert np.abs(eq[0] @ x - eq[1]).max() <= 1e-9 * scale
        assert np.all(np.abs(ineq[0][active] @ x - ineq[1][active]) <= 1e-9 * scale)
        counts["feasible"] += 1
    print(f"n = {n}: {counts}, max |x − x_clarabel| {worst_clarabel:.1e}, |x − x_quadprog| {worst_quadprog:.1e}")
    assert worst_clarabel < 1e-6
    assert worst_quadprog < 1e-9
    assert counts["feasible"] >= 300 and counts["infeasible"] >= 100


def test_bad_input_is_refused() -> None:
    h = np.eye(2)
    with pytest.raises(opspace.SingularError):
        opspace.solve_qp(-h, [0.0, 0.0])
    with pytest.raises(opspace.DimensionError):
        opspace.solve_qp(np.eye(3), [0.0, 0.0])
    with pytest.raises(opspace.DimensionError):
        opspace.solve_qp(h, [np.nan, 0.0])
    with pytest.raises(opspace.DimensionError):
        opspace.solve_qp(h, [0.0, 0.0], inequalities=(np.ones((2, 3)), [0.0, 0.0]))
    with pytest.raises(opspace.OptionError):
        opspace.solve_qp(h, [0.0, 0.0], inequalities=np.ones(3))  # type: ignore[arg-type]
    x, active = opspace.solve_qp(h, [-2.0, 3.0], inequalities=(np.vstack([np.eye(2), -np.eye(2)]), [0, 0, -1, -1]))
    np.testing.assert_allclose(x, [1.0, 0.0], atol=1e-15)
    assert active == [1, 2]
