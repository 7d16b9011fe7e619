"""The observer from Python: design on a small standard plant, agreement with scipy on a
well-scaled case, the real-time runtime, and refusals."""
import numpy as np
import pytest
import scipy.linalg

import poise


def small_plant():
    m, j, w, zeta = 12.0, 0.4, 2 * np.pi * 120.0, 0.01
    a = np.zeros((6, 6))
    a[0, 1] = a[2, 3] = a[4, 5] = 1
    a[5, 4], a[5, 5] = -w * w, -2 * zeta * w
    bu = np.array([[0, 0], [1 / m, 1 / m], [0, 0], [0.25 / j, -0.25 / j], [0, 0], [0.2, 0.2]])
    bd = np.array([[0], [1 / m], [0], [0.05 / j], [0], [-0.25]])
    cy = np.array([[1, 0, 0.28, 0, 0.1, 0], [1, 0, -0.28, 0, 0.1, 0]])
    cz = np.array([[1, 0, 0.05, 0, -0.2, 0]])
    return poise.StateSpace(a, np.hstack([bu, bd]), np.vstack([cy, cz]), np.zeros((3, 3)),
                            inputs=["u1", "u2", "d1"], input_groups=["u", "u", "d"],
                            outputs=["y1", "y2", "z1"], output_groups=["y", "y", "z"])


def test_design_matches_scipy_on_a_well_scaled_case():
    plant = small_plant()
    tuning = poise.ObserverTuning(r=1e-6, q=1.0, q_s=1e-2)
    d = poise.design_observer(plant, poise.DisturbanceModel.integrator(1), tuning, 1e-4)
    assert d.ok() and d.nstates == 7
    # The same CARE with scipy on the augmented model built by hand (eq. (12)).
    a = np.zeros((7, 7))
    a[:6, :6] = plant.A
    a[:6, 6] = plant.B[:, 2]
    cy = np.hstack([plant.C[:2], np.zeros((2, 1))])
    bw = np.zeros((7, 1))
    bw[6, 0] = 1
    bu = np.vstack([plant.B[:, :2], np.zeros((1, 2))])
    qn = bw @ bw.T * tuning.q + tuning.q_s * bu @ bu.T
    x = scipy.linalg.solve_continuous_are(a.T, cy.T, qn, tuning.r * np.eye(2))
    np.testing.assert_allclose(d.X, x, rtol=1e-6, atol=1e-9 * np.abs(x).max())
    np.testing.assert_allclose(d.L, x @ cy.T / tuning.r, rtol=1e-6,
                               atol=1e-9 * np.abs(d.L).max())


def test_runtime_estimates_a_constant_disturbance_on_the_exact_model():
    plant = small_plant()
    ts = 1e-4
    d = poise.design_observer(plant, poise.DisturbanceModel.integrator(1),
                              poise.ObserverTuning(r=1e-22), ts)
    # Simulate the plant open loop with zero input and a constant 1 N disturbance (sampled).
    sysd = poise.c2d(plant, ts)
    n = 4000
    uu = np.zeros((n, 3))
    uu[:, 2] = 1.0
    out = poise.lsim(sysd, uu)
    rt = poise.ObserverRuntime(d)
    est = rt.run(np.zeros((n, 2)), out[:, :2])
    assert abs(est[-1, 1] - 1.0) < 1e-3           # d_hat
    assert abs(est[-1, 0] - out[-1, 2]) < 1e-6 * abs(out[-1, 2])  # z_hat


def test_modal_and_dense_runtimes_agree():
    plant = small_plant()
    d = poise.design_observer(plant, poise.DisturbanceModel.integrator(1),
                              poise.ObserverTuning(r=1e-22), 1e-4)
    rng = np.random.default_rng(3)
    u = 0.1 * rng.standard_normal((500, 2))
    y = 1e-6 * rng.standard_normal((500, 2))
    modal = poise.ObserverRuntime(d)
    dense = poise.ObserverRuntime(d, realization="dense")
    assert modal.realization == "modal"
    assert dense.realization == "dense"
    assert modal.modal_condition_number < 1e6
    a, b = modal.run(u, y), dense.run(u, y)
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-10 * np.abs(b).max())
    np.testing.assert_allclose(modal.state, dense.state, rtol=0,
                               atol=1e-10 * np.abs(dense.state).max())
    with pytest.raises(ValueError, match="realization: expected 'auto', 'modal' or 'dense'"):
        poise.ObserverRuntime(d, realization="fast")


def test_bad_designs_are_refused():
    plant = small_plant()
    with pytest.raises(ValueError, match="r: expected a positive"):
        poise.design_observer(plant, poise.DisturbanceModel.integrator(1),
                              poise.ObserverTuning(r=0.0), 1e-4)
    with pytest.raises(poise.ObserverDesignError, match="not stabilizable|stabiliz"):
        poise.design_observer(plant, poise.DisturbanceModel.integrator(1),
                              poise.ObserverTuning(q_s=0.0), 1e-4)
    d = poise.design_observer(plant, poise.DisturbanceModel.integrator(1),
                              poise.ObserverTuning(q_s=0.0), 1e-4, check=False)
    assert d.status == poise.ObserverStatus.not_stabilizable


def test_observer_files_round_trip(tmp_path):
    plant = small_plant()
    d = poise.design_observer(plant, poise.DisturbanceModel.integrator(1),
                              poise.ObserverTuning(r=1e-18), 1e-4)
    rng = np.random.default_rng(5)
    u, y = rng.standard_normal((300, 2)), 1e-6 * rng.standard_normal((300, 2))
    want = poise.ObserverRuntime(d).run(u, y)
    for name in ("obs.json", "obs.mat"):
        poise.save_observer(str(tmp_path / name), d, plant)
        back, names = poise.load_observer(str(tmp_path / name))
        assert names == {"u": ["u1", "u2"], "y": ["y1", "y2"], "z": ["z1"], "d": ["d1"]}
        np.testing.assert_array_equal(poise.ObserverRuntime(back).run(u, y), want)
    # The MAT-file holds the estimator as MATLAB's ss(A, B, C, D, Ts) expects.
    import scipy.io
    mat = scipy.io.loadmat(str(tmp_path / "obs.mat"))
    sysd = d.discrete_system()
    np.testing.assert_array_equal(mat["A"], sysd.A)
    np.testing.assert_array_equal(mat["D"], sysd.D)
    assert mat["Ts"][0, 0] == 1e-4
    header = poise.observer_c_header(d, "obs")
    assert "static void obs_step(" in header and "#define OBS_N 7" in header
    with pytest.raises(ValueError, match="expected .json, .mat or .h"):
        poise.save_observer(str(tmp_path / "obs.txt"), d, plant)
