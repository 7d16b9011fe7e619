"""A moving point of interest from Python and the command line (docs/method.md §9)."""
import json
import math
import os
import subprocess

import numpy as np
import pytest

import poise

BUILD = os.environ.get("POISE_BUILD_DIR", "build")
POISE = os.path.join(BUILD, "bin", "poise")


@pytest.fixture(scope="module")
def scan():
    return poise.run_scan(quick=True)


def test_scan_path_is_a_meander_at_constant_speed():
    p = poise.ScanPath(poise.ScanSpec(lines=3, speed_m_s=0.5))
    assert p.line_spacing_m == pytest.approx(0.15)
    assert p.duration_s == pytest.approx(3 * 0.3 / 0.5 + 2 * math.pi * 0.075 / 0.5)
    pts = p.sample(1000.0)
    v = np.hypot(*np.diff(pts, axis=0).T) * 1000.0
    assert v.min() == pytest.approx(0.5, rel=1e-3) and v.max() == pytest.approx(0.5, rel=1e-3)
    assert p.position(0.0) == pytest.approx((-0.15, -0.15))
    with pytest.raises(ValueError, match="scan.lines"):
        poise.ScanPath(poise.ScanSpec(lines=0))


def test_summary_has_the_documented_keys_and_figures(scan):
    m = scan.summary()["moving"]
    assert m["positions_identified"] == 9
    assert m["holdout_rel_error_1_50hz"] <= 0.05
    s = m["scan"]
    assert s["speed_m_s"] == 0.25
    for k in ("rb", "fixed", "scheduled"):
        assert s[k]["rms_ez"] > 0 and s[k]["max_abs_ma"] > 0
    assert s["scheduled"]["rms_ez"] <= 0.5 * s["fixed"]["rms_ez"]
    assert s["scheduled"]["rms_ez"] <= 0.1 * s["rb"]["rms_ez"]
    assert m["stability"]["stable"] is True


def test_the_result_exposes_the_model_the_designs_and_the_estimates(scan):
    model = scan.model
    th = model.parameters_at(0.0, 0.0)
    n = model.num_flexible + model.rigid_rank
    assert th.shape == (2 * n + 4 + 4 + 1,)
    a, b = model.plant_at(0.1, -0.05), model.plant_at(-0.1, 0.1)
    assert a["A"].shape == (2 * n, 2 * n)
    np.testing.assert_array_equal(a["A"], b["A"])
    sched = scan.schedule
    assert sched.num_designs == len(sched.grid_x) * len(sched.grid_y)
    assert np.all(np.diff(sched.grid_x) > 0)
    zh = scan.z_hat
    assert set(zh) == {"rb", "fixed", "scheduled"}
    assert zh["scheduled"].shape == scan.z.shape


def test_poise_scan_writes_summary_data_and_report(tmp_path):
    out = tmp_path / "scan"
    proc = subprocess.run([POISE, "scan", "--quick", "--quiet", "--out", str(out)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    s = json.loads((out / "summary.json").read_text())
    for key in ("positions_identified", "holdout_rel_error_1_50hz", "scan", "stability"):
        assert key in s["moving"]
    assert (out / "report.html").stat().st_size > 100000
    d = json.loads((out / "data.json").read_text())
    assert d["kind"] == "scan" and len(d["moving"]["heatmap"]["maps"]) >= 1


def test_a_bad_scan_section_is_refused_by_key(tmp_path):
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[scan]\nlines = 0\n")
    out = tmp_path / "out"
    proc = subprocess.run([POISE, "scan", "--quiet", "--config", str(cfg), "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "scan.lines" in proc.stderr
    assert not out.exists()
    cfg.write_text("[scan]\nspeeed_m_s = 1\n")
    proc = subprocess.run([POISE, "scan", "--quiet", "--config", str(cfg), "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "unknown key scan.speeed_m_s" in proc.stderr


def test_records_carry_their_position_into_a_position_dependent_fit(tmp_path):
    stage = poise.Stage()
    ms = poise.design_multisine(poise.MultisineSpec())
    frfs = []
    for x, y in ((-0.1, -0.1), (0.1, -0.1), (-0.1, 0.1), (0.1, 0.1)):
        opt = poise.ExperimentOptions()
        opt.periods = 3
        opt.position = poise.PlatePoint(x, y)
        recs = poise.run_identification_experiments(stage, ms, opt)
        assert all(r.position == pytest.approx((x, y)) for r in recs)
        path = str(tmp_path / f"rec_{x}_{y}.csv")
        poise.write_time_record(path, recs[-1])
        assert poise.read_time_record(path).position == pytest.approx((x, y))
        frfs.append((x, y, poise.estimate_frf(recs)))
    model = poise.fit_position_model(frfs, num_modes=2, rigid_rank=3)
    assert model.degree == (1, 1)
    assert model.freq_hz[0] == pytest.approx(117.7, abs=1.0)
    assert model.positions.shape == (4, 2)
