"""The stage from Python: config attributes and TOML, modes, standard plant, simulation."""
import numpy as np
import pytest

import poise


def test_config_attributes_and_toml_round_trip():
    c = poise.default_stage_config()
    assert c.length_x_m == 0.6 and c.thickness_m == 0.06 and c.elements_x == 16
    c.thickness_m = 0.05
    c.sensors = [(0.28, 0.15), (-0.15, 0.28), (-0.28, -0.15), (0.15, -0.28), (0.0, 0.3)]
    c.poi = (0.1, -0.05)
    back = poise.StageConfig.from_toml(c.to_toml())
    assert back == c
    assert len(back.sensors) == 5 and tuple(back.poi) == (0.1, -0.05)


def test_bad_config_names_the_key():
    c = poise.default_stage_config()
    c.thickness_m = -0.01
    with pytest.raises(ValueError, match=r"plate.thickness_m: expected > 0, got -0.01"):
        c.validate()
    with pytest.raises(ValueError, match="unknown key plate.thicknes"):
        poise.StageConfig.from_toml("[plate]\nthicknes = 0.06\n")
    c = poise.default_stage_config()
    c.sensors = [(0.28, 0.15), (-0.15, 0.28)]
    with pytest.raises(ValueError, match="geometry.sensors: expected at least 3, got 2"):
        poise.Stage(c)


def test_modes_and_standard_plant():
    s = poise.Stage(poise.default_stage_config())
    f = np.asarray(s.modes_hz())
    assert s.num_rigid_modes == 3
    assert f.shape == (20,) and np.all(np.diff(f) >= 0)
    assert 100 <= f[0] <= 140 and f[-1] >= 1500
    assert 10 <= s.mass_kg <= 15
    p = s.standard_plant()
    assert (p["nu"], p["nd"], p["ny"], p["nz"]) == (4, 1, 4, 1)
    assert p["A"].shape == (46, 46) and p["B"].shape == (46, 5) and p["C"].shape == (5, 46)
    # Modal structure: each 2×2 block has eigenvalues −ζω ± jω√(1−ζ²).
    ev = np.linalg.eigvals(p["A"])
    assert np.max(np.abs(ev.imag)) == pytest.approx(2 * np.pi * f[-1] * np.sqrt(1 - 1e-4), rel=1e-9)
    sys = p["system"]
    assert [c.group for c in sys.inputs] == ["u"] * 4 + ["d"]
    T = s.rigid_body_T()
    assert T.shape == (1, 4)
    m = s.margins()
    assert m["closed_loop_stable"]
    assert np.all(m["phase_margin_deg"] > 30)


def test_simulation_is_deterministic_and_logs_everything():
    s = poise.Stage()
    kw = dict(num_samples=2000, seed=7, random_walk_intensity=1e-2, sines=[(0.1, 10.0, 0.0)])
    a = poise.simulate_closed_loop(s, **kw)
    b = poise.simulate_closed_loop(s, **kw)
    for key in ("u", "y", "z", "d"):
        assert np.array_equal(a[key], b[key])
    assert a["u"].shape == (2000, 4) and a["y"].shape == (2000, 4) and a["z"].shape == (2000, 1)
    assert a["fs_hz"] == 10000.0 and a["t"][1] == pytest.approx(1e-4)
    exc = np.sin(np.arange(2000) * 0.01)
    c = poise.simulate_closed_loop(s, 2000, sensor_noise_m=0.0, excitation=exc, excited_input=4)
    assert c["excited"] == 4
    assert np.allclose(c["d"][:, 0], exc)
    assert np.allclose(c["r"][:, 0], exc)
