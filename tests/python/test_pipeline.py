"""The measured-data pipeline from Python: poise.run_auto on the virtual stage's records, with
the simulator used only to make the records and to score the result."""
import json
import os
import tempfile

import numpy as np
import pytest

import poise


@pytest.fixture(scope="module")
def auto():
    stage = poise.Stage()
    ms = poise.design_multisine(fs_hz=10000, f0_hz=1, f_max_hz=150)
    opt = poise.ExperimentOptions()
    opt.periods = 8
    opt.transient_periods = 1
    records = poise.run_identification_experiments(stage, ms, opt)
    names = ["u1", "u2", "u3", "u4", "d1"]
    return stage, names, poise.run_auto(records, names, transient_periods=0)


def test_rank_modes_noise_and_r_from_the_records(auto):
    stage, names, res = auto
    assert res.rigid_rank == 3, res.order_decision
    assert res.modes >= 1, res.order_decision
    f1 = stage.modes_hz()[0]
    assert res.p2.report.modes[0].freq_hz == pytest.approx(f1, rel=5e-3)
    np.testing.assert_allclose(res.noise_m, 1e-9, rtol=0.3)
    assert res.noise_source == "records"
    sel = res.r_p2
    assert sel["criterion_kind"] == "budget" and sel["budget_record"] == "d1"
    i = int(np.nanargmin(sel["criterion"]))
    assert sel["chosen_r"] == sel["r"][i]
    assert res.observer_p2.status == poise.ObserverStatus.success


def test_summary_and_files(auto):
    _, names, res = auto
    s = res.summary()
    assert s["rigid_rank"] == 3 and s["modes"] == res.modes
    for rec in names:
        m = s["records"][rec]["metrics"]
        assert set(m) == {"rb", "P1", "P2"}
        if rec.startswith("u"):
            assert m["P2"]["rms_ez"] < m["rb"]["rms_ez"] / 50, rec
    with tempfile.TemporaryDirectory() as d:
        res.write(d)
        want = {"frf.json", "p1.json", "p2.json", "observer_p1.json", "observer_p2.json",
                "validation.json", "report.html", "summary.json"}
        assert want <= set(os.listdir(d))
        with open(os.path.join(d, "summary.json"), encoding="utf-8") as fh:
            assert json.load(fh)["observers"]["P2"]["r"] == res.r_p2["chosen_r"]


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="no records"):
        poise.run_auto([])
    with pytest.raises(ValueError, match="names"):
        poise.run_auto([poise.TimeRecord()], ["a", "b"])


def test_noise_from_the_innovations(auto):
    """Step 6 on the four actuator records (their non-periodic part; d1 is excited at d and left
    out): P1, without the resonances, leaves strongly correlated innovations; P2's estimate of
    the sensor noise is near the simulator's 1 nm."""
    _, _, res = auto
    p1, p2 = res.als_p1, res.als_p2
    assert p1["ran"] and p2["ran"], (p1["reason"], p2["reason"])
    assert p1["records"] == ["u1", "u2", "u3", "u4"]
    assert not p1["whiteness"].white
    assert p2["whiteness"].max_autocorrelation < p1["whiteness"].max_autocorrelation
    np.testing.assert_allclose(p2["estimate"].sigma_m, 1e-9, rtol=0.1)
    s = res.summary()["observers"]["P2"]["als"]
    for key in ("q", "R", "whiteness_p", "predicted_std_ez", "measured_std_ez"):
        assert key in s, key
    assert s["R"] == pytest.approx(list(p2["estimate"].R.diagonal()))
