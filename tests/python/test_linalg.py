"""Tests of poise's linalg bindings against scipy (the oracle), CAREX/DAREX digits, and the
badly scaled observer sweep where scipy fails.

Run: PYTHONPATH=build-linalg/python /usr/bin/python3 -m pytest -q tests/python/test_linalg.py
`/usr/bin/python3 tests/python/test_linalg.py` prints the accuracy tables of docs/riccati.md.
"""
import math
import os
import sys
import warnings

import numpy as np
import pytest
import scipy.linalg as sl

import poise

# ---------------------------------------------------------------------------------------------
# Residuals, independent of both solvers (the scale of include/poise/linalg/riccati.h).


def care_residual(a, b, q, r, x, e=None, s=None):
    n, m = b.shape
    e = np.eye(n) if e is None else e
    s = np.zeros((n, m)) if s is None else s
    xe = x @ e
    f = b.T @ xe + s.T
    g = f.T @ np.linalg.solve(r, f)
    atxe = a.T @ xe
    res = atxe + atxe.T - g + q
    return np.linalg.norm(res) / (np.linalg.norm(q) + 2 * np.linalg.norm(atxe) + np.linalg.norm(g))


def dare_residual(a, b, q, r, x, e=None, s=None):
    n, m = b.shape
    e = np.eye(n) if e is None else e
    s = np.zeros((n, m)) if s is None else s
    f = b.T @ x @ a + s.T
    g = f.T @ np.linalg.solve(r + b.T @ x @ b, f)
    atxa = a.T @ x @ a
    etxe = e.T @ x @ e
    res = atxa - etxe - g + q
    return np.linalg.norm(res) / (np.linalg.norm(q) + np.linalg.norm(atxa) + np.linalg.norm(etxe)
                                  + np.linalg.norm(g))


def care_stable(a, b, r, x, e=None, s=None):
    n, m = b.shape
    e = np.eye(n) if e is None else e
    s = np.zeros((n, m)) if s is None else s
    k = np.linalg.solve(r, b.T @ x @ e + s.T)
    return np.max(np.linalg.eigvals(np.linalg.solve(e, a - b @ k)).real) < 0


def dare_stable(a, b, r, x, e=None, s=None):
    n, m = b.shape
    e = np.eye(n) if e is None else e
    s = np.zeros((n, m)) if s is None else s
    k = np.linalg.solve(r + b.T @ x @ b, b.T @ x @ a + s.T)
    return np.max(np.abs(np.linalg.eigvals(np.linalg.solve(e, a - b @ k)))) < 1


def random_problem(n, m, seed, discrete=False):
    rng = np.random.default_rng(seed)
    a = rng.standard_normal((n, n))
    if discrete:
        a *= 1.3 / np.max(np.abs(np.linalg.eigvals(a)))
    b = rng.standard_normal((n, m))
    c = rng.standard_normal((n, n))
    q = c.T @ c
    w = rng.standard_normal((m, m))
    r = w @ w.T + m * np.eye(m)
    return a, b, q, r


# ---------------------------------------------------------------------------------------------
# Random problems against scipy.


@pytest.mark.parametrize("n,m", [(1, 1), (3, 1), (6, 2), (12, 3), (30, 6)])
def test_care_matches_scipy_on_random_problems(n, m):
    for seed in range(4):
        a, b, q, r = random_problem(n, m, 100 * n + seed)
        x = poise.solve_continuous_are(a, b, q, r)
        xs = sl.solve_continuous_are(a, b, q, r)
        assert np.linalg.norm(x - xs) <= 1e-9 * np.linalg.norm(xs)
        assert care_residual(a, b, q, r, x) < 1e-13
        assert care_stable(a, b, r, x)
        res = poise.solve_care(a, b, q, r)
        assert res.ok and res.status == "success" and res.status_code == poise.RiccatiStatus.success
        assert res.X.shape == (n, n) and res.K.shape == (m, n)
        assert res.closed_loop_poles.shape == (n,)
        assert res.residual < 1e-13 and 0 < res.rcond <= 1


@pytest.mark.parametrize("n,m", [(1, 1), (3, 1), (6, 2), (12, 3), (30, 6)])
def test_dare_matches_scipy_on_random_problems(n, m):
    for seed in range(4):
        a, b, q, r = random_problem(n, m, 200 * n + seed, discrete=True)
        x = poise.solve_discrete_are(a, b, q, r)
        xs = sl.solve_discrete_are(a, b, q, r)
        assert np.linalg.norm(x - xs) <= 1e-9 * np.linalg.norm(xs)
        assert dare_residual(a, b, q, r, x) < 1e-13
        assert dare_stable(a, b, r, x)


def test_generalized_forms_match_scipy():
    rng = np.random.default_rng(7)
    n, m = 5, 2
    a = rng.standard_normal((n, n))
    b = rng.standard_normal((n, m))
    q = np.eye(n)
    r = np.eye(m) * 2
    e = np.eye(n) + 0.2 * rng.standard_normal((n, n))
    s = 0.1 * rng.standard_normal((n, m))
    for fp, fs, resid in ((poise.solve_continuous_are, sl.solve_continuous_are, care_residual),
                          (poise.solve_discrete_are, sl.solve_discrete_are, dare_residual)):
        aa = a if fp is poise.solve_continuous_are else 0.5 * a
        x = fp(aa, b, q, r, e, s)
        xs = fs(aa, b, q, r, e, s)
        assert np.linalg.norm(x - xs) <= 1e-9 * np.linalg.norm(xs)
        assert resid(aa, b, q, r, x, e, s) < 1e-13
        # keyword names as in scipy
        x2 = fp(a=aa, b=b, q=q, r=r, e=e, s=s)
        assert np.array_equal(x, x2)


def test_scipy_argument_forms():
    # scalars and 1-element arrays for r, lists for matrices, balanced=False
    a = [[0.0, 1.0], [0.0, 0.0]]
    b = [[0.0], [1.0]]
    q = np.diag([1.0, 2.0])
    for r in (1, 1.0, [1.0], np.array([[1.0]])):
        np.testing.assert_allclose(poise.solve_continuous_are(a, b, q, r), [[2, 1], [1, 2]],
                                   rtol=1e-14)
    np.testing.assert_allclose(poise.solve_continuous_are(a, b, q, 1, balanced=False),
                               [[2, 1], [1, 2]], rtol=1e-14)


def test_array_layouts_give_the_same_solution():
    # float64 arrays are read straight from their buffers: C and Fortran order, strided views,
    # negative strides, read-only and integer input must all mean the same matrices.
    rng = np.random.default_rng(3)
    n, m = 6, 2
    a, b = rng.standard_normal((n, n)), rng.standard_normal((n, m))
    q, r = np.eye(n), np.eye(m)
    x = poise.solve_continuous_are(a, b, q, r)
    big = np.zeros((2 * n, 3 * n))
    big[::2, ::3] = a
    flipped = np.ascontiguousarray(a[::-1, ::-1])[::-1, ::-1]
    readonly = a.copy()
    readonly.flags.writeable = False
    for aa in (np.asfortranarray(a), big[::2, ::3], flipped, readonly, a.T.copy().T):
        assert np.array_equal(poise.solve_continuous_are(aa, b, q, r), x)
    bf = np.asfortranarray(b)
    assert np.array_equal(poise.solve_continuous_are(a, bf, q, r), x)
    assert np.array_equal(poise.solve_continuous_are(a, b, q.astype(int), r.astype(np.int32)), x)
    xd = poise.solve_discrete_are(0.3 * a, b, q, r)
    assert np.array_equal(poise.solve_discrete_are(np.asfortranarray(0.3 * a), b, q, r), xd)


# ---------------------------------------------------------------------------------------------
# Errors.


def test_bad_input_raises_value_error_naming_the_matrix():
    sq, nsq = np.eye(3), np.ones((3, 2))
    for f in (poise.solve_continuous_are, poise.solve_discrete_are, poise.solve_care,
              poise.solve_dare):
        with pytest.raises(ValueError, match="A: expected a square matrix, got 3×2"):
            f(nsq, sq, sq, sq)
        with pytest.raises(ValueError, match="Q: expected 3×3 symmetric, got 3×2"):
            f(sq, sq, nsq, sq)
        with pytest.raises(ValueError, match="R: expected 3×3 symmetric, got 2×2"):
            f(sq, sq, sq, np.eye(2))
        with pytest.raises(ValueError, match="Q: expected 3×3 symmetric"):
            f(sq, sq, np.arange(9.0).reshape(3, 3), sq)
        with pytest.raises(ValueError, match="E: expected 3×3"):
            f(sq, sq, sq, sq, np.eye(2))
        with pytest.raises(ValueError, match="S: expected 3×3"):
            f(sq, sq, sq, sq, None, nsq)
        for k in range(6):
            args = [sq, sq, sq, sq, sq, sq]
            bad = np.full((3, 3), np.nan)
            args[k] = bad
            with pytest.raises(ValueError, match="expected finite entries"):
                f(*args)
        with pytest.raises(ValueError, match="R: expected 3×3 symmetric positive"):
            f(sq, sq, sq, -sq)
        with pytest.raises(ValueError, match="complex"):
            f(sq * 1j, sq, sq, sq)
    with pytest.raises(ValueError, match="R: expected 3×3 symmetric positive definite"):
        poise.solve_continuous_are(sq, sq, sq, np.diag([1.0, 1.0, 0.0]))


def test_unstabilizable_raises_not_stabilizable_and_result_has_no_x():
    a = np.diag([1.0, -1.0])
    b = np.array([[0.0], [1.0]])
    assert issubclass(poise.NotStabilizableError, RuntimeError)
    assert issubclass(poise.RiccatiError, RuntimeError)
    with pytest.raises(RuntimeError):
        poise.solve_continuous_are(a, b, np.eye(2), 1)
    res = poise.solve_care(a, b, np.eye(2), 1)
    assert not res.ok and not res
    assert res.status in ("not stabilizable", "singular U1")
    assert res.X.size == 0 and res.message
    ad = np.diag([2.0, 0.5])
    with pytest.raises(RuntimeError):
        poise.solve_discrete_are(ad, b, np.eye(2), 1)
    # on the boundary: unreachable observed integrator
    with pytest.raises(poise.RiccatiError, match="eigenvalues on boundary"):
        poise.solve_continuous_are(np.diag([0.0, -1.0]), b, np.eye(2), 1)


# ---------------------------------------------------------------------------------------------
# Gains with python-control's signatures.


def test_lqr_lqe_dlqe_follow_python_control():
    rng = np.random.default_rng(11)
    n, m, p = 5, 2, 2
    a = rng.standard_normal((n, n))
    b = rng.standard_normal((n, m))
    c = rng.standard_normal((p, n))
    q, r = np.eye(n), np.eye(m)
    K, S, E = poise.lqr(a, b, q, r)
    np.testing.assert_allclose(S, sl.solve_continuous_are(a, b, q, r), rtol=1e-9)
    np.testing.assert_allclose(K, np.linalg.solve(r, b.T @ S), rtol=1e-9)
    assert np.max(E.real) < 0
    g = poise.lqr(a, b, q, r)
    assert np.array_equal(g.K, K) and g.riccati.ok
    # Kalman gain = LQR gain of the dual
    G = rng.standard_normal((n, 2))
    QN, RN = np.eye(2), np.eye(p) * 0.1
    L, P, El = poise.lqe(a, G, c, QN, RN)
    Kd, Sd, _ = poise.lqr(a.T, c.T, G @ QN @ G.T, RN)
    np.testing.assert_allclose(L, Kd.T, rtol=1e-12)
    np.testing.assert_allclose(P, Sd, rtol=1e-12)
    # discrete: predictor L = A M
    ad = a * 0.9 / np.max(np.abs(np.linalg.eigvals(a)))
    k = poise.dlqe(ad, G, c, QN, RN)
    Ld, Pd, Ed = k
    np.testing.assert_allclose(Ld, ad @ k.M, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(Pd, sl.solve_discrete_are(ad.T, c.T, G @ QN @ G.T, RN), rtol=1e-9)
    np.testing.assert_allclose(k.M, Pd @ c.T @ np.linalg.inv(c @ Pd @ c.T + RN), rtol=1e-10)
    assert np.max(np.abs(Ed)) < 1
    Kd2, Sd2, Ed2 = poise.dlqr(ad, b, q, r)
    np.testing.assert_allclose(Sd2, sl.solve_discrete_are(ad, b, q, r), rtol=1e-9)
    # cross terms as keywords
    N = 0.1 * rng.standard_normal((n, m))
    Kn, Sn, _ = poise.lqr(a, b, q + N @ np.linalg.solve(r, N.T), r, N=N)
    np.testing.assert_allclose(Kn, np.linalg.solve(r, b.T @ Sn + N.T), rtol=1e-9)
    with pytest.raises(ValueError):
        poise.lqr(a, b, q)


# ---------------------------------------------------------------------------------------------
# CAREX / DAREX. Data: SLICOT BB01AD / BB02AD at default parameters, as listed in scipy's
# scipy/linalg/tests/test_solvers.py (re-typed; the .npz examples are read from the installed
# scipy's test data when present). Exact solutions as derived in
# src/linalg/benchmark_collections_test.cc.


def _carex_cases():
    e6, e7 = 1e-6, 1e-7
    cs = []
    cs.append(("carex1", np.array([[0, 1], [0, 0.]]), np.array([[0], [1.]]), np.diag([1., 2.]),
               np.eye(1), np.array([[2, 1], [1, 2.]])))
    cs.append(("carex2", np.array([[4, 3], [-4.5, -3.5]]), np.array([[1], [-1.]]),
               np.array([[9, 6], [6, 4.]]), np.eye(1), None))
    cs.append(("carex3", np.array([[0, 1, 0, 0], [0, -1.89, 0.39, -5.53],
                                   [0, -0.034, -2.98, 2.43], [0.034, -0.0011, -0.99, -0.21]]),
               np.array([[0, 0], [0.36, -1.6], [-0.95, -0.032], [0.03, 0]]),
               np.array([[2.313, 2.727, 0.688, 0.023], [2.727, 4.271, 1.148, 0.323],
                         [0.688, 1.148, 0.313, 0.102], [0.023, 0.323, 0.102, 0.083]]),
               np.eye(2), None))
    a4 = np.array([[-0.991, 0.529, 0, 0, 0, 0, 0, 0], [0.522, -1.051, 0.596, 0, 0, 0, 0, 0],
                   [0, 0.522, -1.118, 0.596, 0, 0, 0, 0], [0, 0, 0.522, -1.548, 0.718, 0, 0, 0],
                   [0, 0, 0, 0.922, -1.64, 0.799, 0, 0], [0, 0, 0, 0, 0.922, -1.721, 0.901, 0],
                   [0, 0, 0, 0, 0, 0.922, -1.823, 1.021], [0, 0, 0, 0, 0, 0, 0.922, -1.943]])
    b4 = np.array([[3.84, 4.00, 37.60, 3.08, 2.36, 2.88, 3.08, 3.00],
                   [-2.88, -3.04, -2.80, -2.32, -3.32, -3.82, -4.12, -3.96]]).T * 0.001
    q4 = np.array([[1.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.1], [0.0, 1.0, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0],
                   [0.0, 0.0, 1.0, 0.0, 0.0, 0.5, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0],
                   [0.5, 0.1, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0], [0.0, 0.0, 0.5, 0.0, 0.0, 0.1, 0.0, 0.0],
                   [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1, 0.0], [0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1]])
    cs.append(("carex4", a4, b4, q4, np.eye(2), None))
    a5 = np.array([[-4.019, 5.120, 0., 0., -2.082, 0., 0., 0., 0.870],
                   [-0.346, 0.986, 0., 0., -2.340, 0., 0., 0., 0.970],
                   [-7.909, 15.407, -4.069, 0., -6.450, 0., 0., 0., 2.680],
                   [-21.816, 35.606, -0.339, -3.870, -17.800, 0., 0., 0., 7.390],
                   [-60.196, 98.188, -7.907, 0.340, -53.008, 0., 0., 0., 20.400],
                   [0, 0, 0, 0, 94.000, -147.200, 0., 53.200, 0.],
                   [0, 0, 0, 0, 0, 94.000, -147.200, 0, 0],
                   [0, 0, 0, 0, 0, 12.800, 0.000, -31.600, 0],
                   [0, 0, 0, 0, 12.800, 0.000, 0.000, 18.800, -31.600]])
    b5 = np.array([[0.010, -0.011, -0.151], [0.003, -0.021, 0.000], [0.009, -0.059, 0.000],
                   [0.024, -0.162, 0.000], [0.068, -0.445, 0.000]] + [[0., 0., 0.]] * 4)
    cs.append(("carex5", a5, b5, np.eye(9), np.eye(3), None))
    sq = math.sqrt(1 + e6 * e6)
    x1, x2 = (1 + sq) / e6 ** 2, 1 / (2 + sq)
    cs.append(("carex7", np.diag([1., -2.]), np.array([[e6], [0.]]), np.ones((2, 2)), np.eye(1),
               np.array([[x1, x2], [x2, (1 - e6 * e6 * x2 * x2) / 4]])))
    cs.append(("carex8", np.diag([-0.1, -0.02]), np.array([[0.1, 0], [0.001, 0.01]]),
               np.array([[100, 1000], [1000, 10000.]]), np.ones((2, 2)) + np.diag([1e-6, 0]), None))
    s9 = math.sqrt(2e6 + 1)
    cs.append(("carex9", np.array([[0, 1e6], [0, 0]]), np.array([[0], [1.]]), np.eye(2), np.eye(1),
               np.array([[s9 / 1e6, 1], [1, s9]])))
    f1, f2 = (2 + e7) + math.sqrt((2 + e7) ** 2 + 1), e7 + math.sqrt(e7 ** 2 + 1)
    cs.append(("carex10", np.array([[1 + e7, 1], [1, 1 + e7]]), np.eye(2), np.eye(2), np.eye(2),
               np.array([[f1 + f2, f1 - f2], [f1 - f2, f1 + f2]]) / 2))
    cs.append(("carex11", np.array([[3, 1], [4, 2.]]), np.array([[1], [1.]]),
               np.array([[-11, -5], [-5, -2.]]), np.eye(1), None))
    W = np.array([[1., -2., -2.], [-2., 1., -2.], [-2., -2., 1.]])
    a12 = np.array([[7e6, 2e6, -0.], [2e6, 6e6, -2e6], [0., -2e6, 5e6]]) / 3
    q12 = W @ np.diag([1e-6, 1, 1e6]) @ W / 9
    xk = [1e6 * (ak + math.sqrt(ak * ak + qk / 1e6)) for ak, qk in zip([1e6, 2e6, 3e6], [1e-6, 1, 1e6])]
    cs.append(("carex12", a12, np.eye(3), q12, np.eye(3) * 1e6, (W / 3) @ np.diag(xk) @ (W / 3)))
    cs.append(("carex13", np.array([[0, 0.4, 0, 0], [0, 0, 0.345, 0], [0, -0.524e6, -0.465e6, 0.262e6],
                                    [0, 0, 0, -1e6]]), np.array([[0, 0, 0, 1e6]]).T,
               np.diag([1., 0, 1, 0]), np.eye(1), None))
    cs.append(("carex14", np.array([[-1e-6, 1, 0, 0], [-1, -1e-6, 0, 0], [0, 0, 1e-6, 1],
                                    [0, 0, -1, 1e-6]]), np.ones((4, 1)), np.ones((4, 4)), np.eye(1), None))
    a16 = (np.eye(64, 64, k=-1) + np.eye(64) * (-2.) + np.rot90(sl.block_diag(1, np.zeros((62, 62)), 1))
           + np.eye(64, 64, k=1))
    cs.append(("carex16", a16, np.eye(64), np.eye(64), np.eye(64), None))
    cs.append(("carex17", np.diag(np.ones(20), 1), np.flipud(np.eye(21, 1)),
               np.eye(21, 1) @ np.eye(21, 1).T, np.eye(1), None))
    datadir = os.path.join(os.path.dirname(sl.__file__), "tests", "data")
    for k in (6, 15, 18, 19, 20):
        path = os.path.join(datadir, f"carex_{k}_data.npz")
        if os.path.exists(path):
            with np.load(path) as d:
                cs.append((f"carex{k}", d["A"], d["B"], d["Q"], np.atleast_2d(d["R"]), None))
    return cs


def _darex_cases():
    cs = []
    cs.append(("darex1", np.array([[4, 3], [-4.5, -3.5]]), np.array([[1], [-1.]]),
               np.array([[9, 6], [6, 4.]]), np.eye(1), None))
    cs.append(("darex2", np.array([[0.9512, 0], [0, 0.9048]]), np.array([[4.877, 4.877], [-1.1895, 3.569]]),
               np.array([[0.005, 0], [0, 0.02]]), np.array([[1 / 3, 0], [0, 3]]), None))
    cs.append(("darex3", np.array([[2, -1], [1, 0.]]), np.array([[1], [0.]]), np.array([[0, 0], [0, 1.]]),
               np.zeros((1, 1)), np.eye(2)))
    cs.append(("darex4", np.array([[0, 1], [0, -1.]]), np.array([[1, 0], [2, 1.]]),
               np.array([[-4, -4], [-4, 7.]]) / 11, np.array([[9, 3], [3, 1.]]), None))
    cs.append(("darex5", np.array([[0, 1], [0, 0.]]), np.array([[0], [1.]]), np.array([[1, 2], [2, 4.]]),
               np.eye(1), np.array([[1, 2], [2, 2 + math.sqrt(5)]])))
    cs.append(("darex6", np.array([[0.998, 0.067, 0, 0], [-.067, 0.998, 0, 0], [0, 0, 0.998, 0.153],
                                   [0, 0, -.153, 0.998]]),
               np.array([[0.0033, 0.0200], [0.1000, -.0007], [0.0400, 0.0073], [-.0028, 0.1000]]),
               np.array([[1.87, 0, 0, -0.244], [0, 0.744, 0.205, 0], [0, 0.205, 0.589, 0],
                         [-0.244, 0, 0, 1.048]]), np.eye(2), None))
    cs.append(("darex7", np.array([[0.984750, -.079903, 0.0009054, -.0010765],
                                   [0.041588, 0.998990, -.0358550, 0.0126840],
                                   [-.546620, 0.044916, -.3299100, 0.1931800],
                                   [2.662400, -.100450, -.9245500, -.2632500]]),
               np.array([[0.0037112, 0.0007361], [-.0870510, 9.3411e-6], [-1.198440, -4.1378e-4],
                         [-3.192700, 9.2535e-4]]), np.eye(4) * 1e-2, np.eye(2), None))
    cs.append(("darex8", np.array([[-0.6, -2.2, -3.6, -5.400018], [1.0, 0.6, 0.8, 3.399982],
                                   [0.0, 1.0, 1.8, 3.799982], [0.0, 0.0, 0.0, -0.999982]]),
               np.array([[1.0, -1.0, -1.0, -1.0], [0.0, 1.0, -1.0, -1.0], [0.0, 0.0, 1.0, -1.0],
                         [0.0, 0.0, 0.0, 1.0]]),
               np.array([[2, 1, 3, 6], [1, 2, 2, 5], [3, 2, 6, 11], [6, 5, 11, 22.]]), np.eye(4), None))
    cs.append(("darex9", np.array([[95.4070, 1.9643, 0.3597, 0.0673, 0.0190],
                                   [40.8490, 41.3170, 16.0840, 4.4679, 1.1971],
                                   [12.2170, 26.3260, 36.1490, 15.9300, 12.3830],
                                   [4.1118, 12.8580, 27.2090, 21.4420, 40.9760],
                                   [0.1305, 0.5808, 1.8750, 3.6162, 94.2800]]) * 0.01,
               np.array([[0.0434, -0.0122], [2.6606, -1.0453], [3.7530, -5.5100], [3.6076, -6.6000],
                         [0.4617, -0.9148]]) * 0.01, np.eye(5), np.eye(2), None))
    q10 = np.zeros((6, 6))
    q10[:2, :2] = 1
    q10[3:5, 3:5] = [[1, -1], [-1, 1]]
    cs.append(("darex10", np.kron(np.eye(2), np.diag([1., 1], k=1)), np.kron(np.eye(2), np.array([[0], [0], [1.]])),
               q10, np.array([[3, 0], [0, 1.]]), None))
    a11 = 0.001 * np.array(
        [[870.1, 135.0, 11.59, .5014, -37.22, .3484, 0, 4.242, 7.249],
         [76.55, 897.4, 12.72, 0.5504, -40.16, .3743, 0, 4.53, 7.499],
         [-127.2, 357.5, 817, 1.455, -102.8, .987, 0, 11.85, 18.72],
         [-363.5, 633.9, 74.91, 796.6, -273.5, 2.653, 0, 31.72, 48.82],
         [-960, 1645.9, -128.9, -5.597, 71.42, 7.108, 0, 84.52, 125.9],
         [-664.4, 112.96, -88.89, -3.854, 84.47, 13.6, 0, 144.3, 101.6],
         [-410.2, 693, -54.71, -2.371, 66.49, 12.49, .1063, 99.97, 69.67],
         [-179.9, 301.7, -23.93, -1.035, 60.59, 22.16, 0, 213.9, 35.54],
         [-345.1, 580.4, -45.96, -1.989, 105.6, 19.86, 0, 219.1, 215.2]])
    b11 = 0.001 * np.array([[4.7600, -0.5701, -83.6800], [0.8790, -4.7730, -2.7300], [1.4820, -13.1200, 8.8760],
                            [3.8920, -35.1300, 24.8000], [10.3400, -92.7500, 66.8000], [7.2030, -61.5900, 38.3400],
                            [4.4540, -36.8300, 20.2900], [1.9710, -15.5400, 6.9370], [3.7730, -30.2800, 14.6900]])
    cs.append(("darex11", a11, b11, np.diag([50., 0, 0, 0, 50, 0, 0, 0, 0]), np.eye(3), None))
    cs.append(("darex12", np.array([[0, 1e6], [0, 0]]), np.array([[0], [1.]]), np.eye(2), np.eye(1),
               np.diag([1, 1 + 1e12])))
    a13 = np.array([[16, 10, -2], [10, 13, -8], [-2, -8, 7.]]) / 9
    ev, V = np.linalg.eigh(a13)
    f = 1e6 * (ev ** 2 + np.sqrt(ev ** 4 + 4)) / 2
    cs.append(("darex13", a13, np.eye(3), 1e6 * np.eye(3), 1e6 * np.eye(3), V @ np.diag(f) @ V.T))
    cs.append(("darex14", np.array([[1 - 1e-8, 0, 0, 0], [1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.]]),
               np.array([[1e-8], [0], [0], [0]]), np.diag([0., 0, 0, 1]), np.array([[0.25]]), None))
    cs.append(("darex15", np.eye(100, k=1), np.flipud(np.eye(100, 1)), np.eye(100), np.eye(1),
               np.diag(np.arange(1.0, 101.0))))
    return cs


def _score(solver, resid, stable, a, b, q, r, xref):
    """(relative residual, forward error or None, note) of one solver on one case."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            x = solver(a, b, q, r)
    except Exception as exc:  # noqa: BLE001 - recorded, not asserted, for scipy
        return math.inf, None, type(exc).__name__
    if not np.all(np.isfinite(x)):
        return math.inf, None, "non-finite X"
    note = "" if stable(a, b, r, x) else "NOT STABILIZING"
    fe = None if xref is None else np.linalg.norm(x - xref) / np.linalg.norm(xref)
    return resid(a, b, q, r, x), fe, note


def accuracy_table():
    rows = []
    for kind, cases, fp, fs, resid, stable in (
            ("CARE", _carex_cases(), poise.solve_continuous_are, sl.solve_continuous_are,
             care_residual, care_stable),
            ("DARE", _darex_cases(), poise.solve_discrete_are, sl.solve_discrete_are,
             dare_residual, dare_stable)):
        for name, a, b, q, r, xref in cases:
            rows.append((kind, name, _score(fp, resid, stable, a, b, q, r, xref),
                         _score(fs, resid, stable, a, b, q, r, xref)))
    return rows


def digits(v):
    if v is None:
        return "-"
    if v == 0:
        return "16+"
    if not math.isfinite(v):
        return "fail"
    return f"{max(0.0, -math.log10(v)):.1f}"


@pytest.mark.parametrize("kind,name,case", [("CARE", c[0], c) for c in _carex_cases()]
                         + [("DARE", c[0], c) for c in _darex_cases()])
def test_carex_darex_at_least_as_good_as_scipy(kind, name, case):
    _, a, b, q, r, xref = case
    if kind == "CARE":
        fp, fs, resid, stable = (poise.solve_continuous_are, sl.solve_continuous_are,
                                 care_residual, care_stable)
    else:
        fp, fs, resid, stable = (poise.solve_discrete_are, sl.solve_discrete_are,
                                 dare_residual, dare_stable)
    res_p, fe_p, note_p = _score(fp, resid, stable, a, b, q, r, xref)
    res_s, fe_s, note_s = _score(fs, resid, stable, a, b, q, r, xref)
    print(f"{name}: poise residual {res_p:.1e} fe {fe_p}; scipy residual {res_s:.1e} fe {fe_s} {note_s}")
    assert note_p == "", note_p
    # carex8: R has condition 4e6, the residual itself is only evaluable to about 1e-11
    assert res_p < (2e-11 if name == "carex8" else 1e-12)
    # case by case at least as good as scipy (within a factor 10 of rounding noise)
    assert res_p <= max(10 * res_s, 1e-15)
    if fe_p is not None:
        assert fe_p <= max(10 * fe_s if fe_s is not None else 0.0, 1e-14)


# scipy's own CARE test (scipy/linalg/tests/test_solvers.py, test_solve_continuous_are) with
# poise's solver: the absolute residual X A + Aᵀ X + Q − X B R⁻¹ Bᵀ X, entry-wise within
# 1.5·10^-d for scipy's min_decimal d of each case (carex #k is scipy's "Test Case k-1").
# scipy gives no bound (None) for carex #7, #12, #17, #19, #20. For carex #7 none can hold:
# X11 = (1 + √(1+ε²))/ε² ≈ 2e12 and one ulp of X11 (2.4e-4) moves the (1,1) residual by 4.9e-4,
# so the closed-form solution rounded to double leaves |res| = 4.9e-4 when evaluated in double
# (3.6e-4 in exact arithmetic). There the test asserts what can regress: X equals the closed
# form to 1e-15 relative, X11 lies within one ulp of the root of 2X11 + 1 − ε²X11² = 0 (in
# long double; measured 0.74 ulp on the sign-function path, 0.26 on the QZ path, which gave a
# double-evaluated residual of 1e-16 before the fast path existed) and the absolute residual
# stays at that rounding floor (two ulps of X11 times ∂res₁₁/∂X11 = 2 − 2ε²X11).
SCIPY_CARE_MIN_DECIMAL = (14, 12, 13, 14, 11, 6, None, 5, 7, 14, 14,
                          None, 9, 14, 13, 14, None, 12, None, None)


def scipy_absolute_residual(a, b, q, r, x):
    res = x.dot(a) + a.conj().T.dot(x) + q
    out_fact = x.dot(b)
    return res - out_fact.dot(np.linalg.solve(np.atleast_2d(r), out_fact.conj().T))


@pytest.mark.parametrize("case", _carex_cases(), ids=lambda c: c[0])
def test_scipy_care_suite_bounds_hold_for_poise(case):
    name, a, b, q, r, xref = case
    k = int(name[len("carex"):])
    dec = SCIPY_CARE_MIN_DECIMAL[k - 1]
    x = poise.solve_continuous_are(a, b, q, r)
    res = np.abs(scipy_absolute_residual(a, b, q, r, x)).max()
    print(f"{name} (scipy's Test Case {k - 1}): max |res| {res:.2e}, scipy's bound "
          f"{'none' if dec is None else f'{1.5 * 10.0 ** -dec:.1e}'}")
    if dec is not None:
        assert res < 1.5 * 10.0 ** -dec, (name, res)
    if name == "carex7":
        assert np.linalg.norm(x - xref) / np.linalg.norm(xref) <= 1e-15
        x11 = xref[0, 0]
        floor = 2 * np.spacing(x11) * abs(2 - 2 * b[0, 0] ** 2 * x11)
        assert res <= floor, (res, floor)
        el = np.longdouble(b[0, 0])
        root = (1 + np.sqrt(1 + el * el)) / (el * el)
        assert abs(np.longdouble(x[0, 0]) - root) <= np.spacing(x11), float((x[0, 0] - root) / np.spacing(x11))


# ---------------------------------------------------------------------------------------------
# The observer sweep (SI units; see src/linalg/observer_sweep_test.cc for the model).


def plate_observer_model():
    m, mm, w, zeta = 12.0, 3.0, 2 * math.pi * 120.0, 0.01
    A = np.zeros((5, 5))
    A[0, 1] = 1.0
    A[1, 4] = 1.0 / m
    A[2, 3] = 1.0
    A[3, 2] = -w * w
    A[3, 3] = -2 * zeta * w
    A[3, 4] = 1.5 / mm
    Bu = np.array([[0, 1.0 / m, 0, 1.0 / mm, 0]]).T
    Bd = np.array([[0, 0, 0, 0, 1.0]]).T
    C = np.array([[1, 0, 0.8, 0, 0], [1, 0, -0.6, 0, 0.]])
    Qn = Bd @ Bd.T * 1e2 + Bu @ Bu.T * 1e-2
    return A, C, Qn


def zoh_noise(A, Qn, Ts):
    n = A.shape[0]
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = -A
    M[:n, n:] = Qn
    M[n:, n:] = A.T
    F = sl.expm(M * Ts)
    Ad = F[n:, n:].T
    Qd = Ad @ F[:n, n:]
    return Ad, (Qd + Qd.T) / 2


def sweep_table():
    A, C, Qn = plate_observer_model()
    rows = []
    for k in range(12, 25):
        r = 10.0 ** -k * np.eye(2)
        args = (A.T, C.T, Qn, r)
        rows.append(("CARE", f"r=1e-{k}", _score(poise.solve_continuous_are, care_residual, care_stable, *args, None),
                     _score(sl.solve_continuous_are, care_residual, care_stable, *args, None)))
    Ad, Qd = zoh_noise(A, Qn, 1e-4)
    for sigma in (1e-7, 3e-8, 1e-8, 3e-9, 1e-9, 3e-10, 1e-10):
        args = (Ad.T, C.T, Qd, sigma ** 2 * np.eye(2))
        rows.append(("DARE", f"sigma={sigma:.0e}", _score(poise.solve_discrete_are, dare_residual, dare_stable, *args, None),
                     _score(sl.solve_discrete_are, dare_residual, dare_stable, *args, None)))
    return rows


def test_observer_sweep_poise_succeeds_where_scipy_fails():
    rows = sweep_table()
    scipy_bad = 0
    for kind, label, (res_p, _, note_p), (res_s, _, note_s) in rows:
        print(f"{kind} {label}: poise {res_p:.1e} {note_p}; scipy {res_s:.1e} {note_s}")
        assert note_p == "" and res_p < 1e-13, (label, res_p, note_p)
        if note_s or not res_s < 1e-8:
            scipy_bad += 1
    # recorded, not asserted: how often scipy fails, raises, or loses digits on this sweep
    print(f"scipy failed or lost more than 8 digits on {scipy_bad} of {len(rows)} problems")


if __name__ == "__main__":
    print("| kind | case | poise residual digits | poise forward digits | scipy residual digits | "
          "scipy forward digits | scipy note |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for kind, name, (rp, fp_, _), (rs, fs_, ns) in accuracy_table():
        print(f"| {kind} | {name} | {digits(rp)} | {digits(fp_)} | {digits(rs)} | {digits(fs_)} | {ns} |")
    print()
    print("| kind | problem | poise residual | scipy residual | scipy note |")
    print("| --- | --- | --- | --- | --- |")
    for kind, label, (rp, _, npz), (rs, _, ns) in sweep_table():
        print(f"| {kind} | {label} | {rp:.1e} | {rs:.1e} | {ns} |")
    sys.exit(0)
