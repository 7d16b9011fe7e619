"""The core layer from Python: StateSpace, frequency_response, c2d, feedback."""
import numpy as np
import pytest
import scipy.signal

import poise


def random_system(n, m, p, seed, dt=0.0):
    rng = np.random.default_rng(seed)
    a = rng.standard_normal((n, n))
    if dt:
        a *= 0.9 / np.linalg.norm(a, 2)
    else:
        a -= (np.linalg.norm(a, 2) + 0.5) * np.eye(n)
    return a, rng.standard_normal((n, m)), rng.standard_normal((p, n)), rng.standard_normal((p, m))


def test_frequency_response_matches_scipy_freqresp():
    a, b, c, d = random_system(12, 2, 3, 1)
    sys = poise.ss(a, b, c, d)
    w = np.logspace(-1, 3, 40)
    frf = poise.frequency_response(sys, w)
    assert frf.response.shape == (3, 2, 40)
    for i in range(3):
        for j in range(2):
            num, den = scipy.signal.ss2tf(a, b, c[[i], :], d[[i], :], input=j)
            _, h = scipy.signal.freqs(num[0], den, w)
            np.testing.assert_allclose(frf.response[i, j, :], h, rtol=1e-7)
    frf_hz = poise.frequency_response(sys, freq_hz=w / (2 * np.pi))
    np.testing.assert_allclose(frf_hz.response, frf.response, rtol=1e-12)


def test_c2d_matches_scipy_cont2discrete():
    a, b, c, d = random_system(6, 2, 2, 2)
    sys = poise.ss(a, b, c, d)
    for method in ("zoh", "bilinear"):
        ad, bd, cd, dd, _ = scipy.signal.cont2discrete((a, b, c, d), 1e-3, method=method)
        s = poise.c2d(sys, 1e-3, "tustin" if method == "bilinear" else method)
        np.testing.assert_allclose(s.A, ad, atol=1e-12)
        np.testing.assert_allclose(s.B, bd, atol=1e-12)
        np.testing.assert_allclose(s.C, cd, atol=1e-12)
        np.testing.assert_allclose(s.D, dd, atol=1e-12)
        assert s.dt == 1e-3


def test_lsim_matches_scipy_dlsim():
    a, b, c, d = random_system(5, 1, 2, 3, dt=0.01)
    sys = poise.ss(a, b, c, d, 0.01)
    u = np.random.default_rng(4).standard_normal((200, 1))
    _, y_ref, _ = scipy.signal.dlsim((a, b, c, d, 0.01), u)
    np.testing.assert_allclose(poise.lsim(sys, u), y_ref, rtol=1e-10, atol=1e-12)


def test_bad_input_raises_value_error_naming_the_matrix():
    with pytest.raises(ValueError, match="B: expected 3"):
        poise.ss(np.zeros((3, 3)), np.zeros((2, 1)), np.zeros((1, 3)), np.zeros((1, 1)))
    with pytest.raises(ValueError, match="A: expected finite"):
        poise.ss(np.array([[np.nan]]), np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1)))
    with pytest.raises(ValueError, match="method"):
        poise.c2d(poise.ss(-np.eye(1), np.eye(1), np.eye(1), np.zeros((1, 1))), 0.1, "foh")


def test_groups_select_subsystems():
    sys = poise.StateSpace(-np.eye(2), np.ones((2, 2)), np.ones((3, 2)), np.zeros((3, 2)),
                           inputs=["u1", "d1"], input_groups=["u", "d"],
                           outputs=["y1", "y2", "z1"], output_groups=["y", "y", "z"])
    dz = sys.select("d", "z")
    assert dz.input_labels == ["d1"] and dz.output_labels == ["z1"]
