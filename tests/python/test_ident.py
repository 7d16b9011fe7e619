"""Identification layer from Python: multisine spectrum, FRF coverage on the virtual stage,
P2 resonance, files."""
import os
import tempfile

import numpy as np
import pytest

import poise


def test_multisine_energy_only_on_lines():
    ms = poise.design_multisine(fs_hz=2000, f0_hz=2, f_min_hz=3, f_max_hz=200,
                                lines=poise.LineSet.RANDOM_ODD, crest_iterations=10)
    X = np.fft.rfft(ms.signal)
    on = np.zeros(X.size, bool)
    on[list(ms.line_bins)] = True
    assert np.sum(np.abs(X[~on]) ** 2) < 1e-24 * np.sum(np.abs(X[on]) ** 2)
    np.testing.assert_allclose(np.abs(X[list(ms.line_bins)]), ms.period / 2 * ms.amplitudes, rtol=1e-9)
    assert ms.crest_factor == pytest.approx(np.max(np.abs(ms.signal)) / np.sqrt(np.mean(ms.signal ** 2)))
    with pytest.raises(ValueError, match="f0_hz"):
        poise.design_multisine(f0_hz=3.0)
    with pytest.raises(ValueError, match="unknown option"):
        poise.design_multisine(nonsense=1)


@pytest.fixture(scope="module")
def identified():
    stage = poise.Stage()
    ms = poise.design_multisine(fs_hz=10000, f0_hz=2, f_max_hz=150)
    opt = poise.ExperimentOptions()
    opt.periods = 6
    # 0.5 s periods: one is not enough for the 1 %-damped modes (time constant 0.14 s at
    # 118 Hz) to die out, and the leftover transient inflates the period-to-period variance.
    opt.transient_periods = 2
    records = poise.run_identification_experiments(stage, ms, opt)
    est = poise.estimate_frf(records)
    sysd = poise.c2d(stage.standard_plant()["system"], 1e-4)
    truth = poise.frequency_response(sysd, freq_hz=est.frf.freq_hz)
    return stage, records, est, truth


def test_true_frf_inside_bounds(identified):
    stage, records, est, truth = identified
    assert len(records) == stage.nu + 1
    err = np.abs(est.frf.response - truth.response)
    inside = np.mean(err <= est.bounds)
    assert 0.88 < inside < 0.995, inside


def test_p2_resonance(identified):
    stage, _, est, _ = identified
    opt = poise.FitOptions()
    opt.num_modes = 1
    res = poise.fit_modal(est, opt)
    f1 = stage.modes_hz()[0]
    assert res.report.modes[0].freq_hz == pytest.approx(f1, rel=0.01)
    assert res.model["A"].shape == (8, 8)
    assert res.model["nd"] == 1 and res.model["nz"] == 1
    p1 = poise.fit_rigid_compliance(est)
    assert p1.model["A"].shape == (6, 6)
    assert p1.report.status == poise.FitStatus.CONVERGED


def test_files_round_trip(identified):
    _, records, est, _ = identified
    with tempfile.TemporaryDirectory() as d:
        p = os.path.join(d, "rec.mat")
        poise.write_time_record(p, records[0])
        back = poise.read_time_record(p)
        np.testing.assert_array_equal(back.y, records[0].y)
        assert back.excited == 0
        q = os.path.join(d, "frf.json")
        poise.save_frf(q, est)
        e2 = poise.load_frf(q)
        np.testing.assert_allclose(e2.frf.response, est.frf.response, rtol=1e-15)
        bad = os.path.join(d, "bad.csv")
        with open(bad, "w") as f:
            f.write("# fs_hz = 100\nr,u:u1\n1,2\n")
        with pytest.raises(ValueError, match="bad.csv"):
            poise.read_time_record(bad)


def test_kinds_and_sources(identified):
    _, records, est, _ = identified
    assert est.variance_source == "periods" and est.input_kind == "zoh"
    with tempfile.TemporaryDirectory() as d:
        files = []
        for i, rec in enumerate(records):
            files.append(os.path.join(d, f"u{i + 1}.mat"))
            poise.write_time_record(files[-1], rec)
        r = poise.read_time_record(files[0])
        assert r.source == files[0]
        r.y_kinds = ["acceleration"] * r.y.shape[1]
        r.input_kind = "measured"
        p = os.path.join(d, "acc.csv")
        poise.write_time_record(p, r)
        back = poise.read_time_record(p)
        assert back.y_kinds == ["acceleration"] * r.y.shape[1]
        assert back.input_kind == "measured" and back.source == p
        with pytest.raises(ValueError, match="y_kinds"):
            r.y_kinds = ["jerk"]
        # The estimator names a record by its file: one period of a full multisine is refused.
        recs = [poise.read_time_record(f) for f in files]
        opt = poise.FrfOptions()
        opt.transient_periods = recs[0].num_samples // recs[0].period - 1
        with pytest.raises(ValueError, match="u1.mat: one period"):
            poise.estimate_frf(recs, opt)


def test_cli_chain():
    """poise excite → experiment → frf → fit, end to end, on a short excitation."""
    import subprocess
    build = os.environ.get("POISE_BUILD_DIR")
    exe = os.path.abspath(os.path.join(build, "bin", "poise")) if build else None
    if not exe or not os.path.exists(exe):
        pytest.skip("poise executable not built")
    with tempfile.TemporaryDirectory() as d:
        run = lambda *a: subprocess.run([exe, "-q", *a], cwd=d, capture_output=True, text=True)
        assert run("excite", "--f0", "5", "--out", "ex.json").returncode == 0
        r = run("experiment", "--excitation", "ex.json", "--periods", "4", "--transient", "1",
                "--format", "csv", "--out", "exp")
        assert r.returncode == 0, r.stderr
        files = r.stdout.split()
        assert len(files) == 5
        r = run("frf", *files, "--out", "frf.mat")
        assert r.returncode == 0, r.stderr
        r = run("fit", "--frf", "frf.mat", "--modes", "1", "--out", "p2.json")
        assert r.returncode == 0, r.stderr
        import json
        with open(os.path.join(d, "p2.json")) as f:
            model = json.load(f)
        assert len(model["A"]) == 8
        assert model["fit"]["modes"][0]["freq_hz"] == pytest.approx(poise.Stage().modes_hz()[0], rel=0.01)
        bad = run("frf", files[0], "--out", "x.json")  # one record for five inputs
        assert bad.returncode == 2 and "experiments" in bad.stderr
        assert not os.path.exists(os.path.join(d, "x.json"))


def test_two_references_in_one_record():
    """Two shakers driven at once (r N x 2) through the multi-reference LPM, and the references'
    names through a CSV file."""
    fs, n = 1024.0, 8192
    rng = np.random.default_rng(4)
    ref = rng.standard_normal((n, 2))
    # A static 3 x 2 structure seen through a one-sample delay: P(z) = G z^-1.
    G = np.array([[1.0, 0.5], [-0.3, 2.0], [0.7, 0.1]])
    u = ref @ np.array([[1.0, 0.2], [-0.1, 1.0]]).T
    y = np.vstack([np.zeros((1, 3)), u[:-1] @ G.T]) + 1e-3 * rng.standard_normal((n, 3))
    rec = poise.TimeRecord()
    rec.fs_hz, rec.r, rec.u, rec.y = fs, ref, u, y
    rec.r_channels = [poise.Channel("shaker_a", "r"), poise.Channel("shaker_b", "r")]
    opt = poise.LpmOptions()
    opt.f_min_hz, opt.f_max_hz, opt.step = 10, 400, 50
    est = poise.estimate_frf_lpm([rec], opt)
    assert est.periods == 7  # automatic half-width 7 for two references: q = 6
    f = np.asarray(est.frf.freq_hz)
    truth = G[:, :, None] * np.exp(-2j * np.pi * f / fs)[None, None, :]
    inside = np.mean(np.abs(est.frf.response - truth) <= est.bounds)
    assert 0.85 < inside < 0.995, inside
    with tempfile.TemporaryDirectory() as d:
        p = os.path.join(d, "shakers.csv")
        poise.write_time_record(p, rec)
        with open(p) as fh:
            assert "r:shaker_a,r:shaker_b,u:u1" in fh.read()
        back = poise.read_time_record(p)
        np.testing.assert_array_equal(back.r, ref)
        assert [c.name for c in back.r_channels] == ["shaker_a", "shaker_b"]
    one = poise.TimeRecord()
    one.fs_hz, one.r, one.u, one.y = fs, ref[:, :1], u, y
    with pytest.raises(ValueError, match="m = nu \\+ nd = 2"):
        poise.estimate_frf_lpm([one], opt)
