"""End to end: `poise demo --quick` on the built-in stage reproduces the paper's findings
(docs/method.md, "What the demo shows"), each checked on summary.json."""
import json
import os
import subprocess

import pytest

BUILD = os.environ.get("POISE_BUILD_DIR", "build")
POISE = os.path.join(BUILD, "bin", "poise")


@pytest.fixture(scope="module")
def summary(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    proc = subprocess.run([POISE, "demo", "--quick", "--quiet", "--out", str(out)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    with open(out / "summary.json") as f:
        s = json.load(f)
    assert (out / "data.json").exists()
    assert (out / "report.html").stat().st_size > 100000
    return s


def at(s, name, f_hz):
    fr = s["frequency_response"]
    return fr["d_to_ez_abs"][name][fr["freq_hz"].index(f_hz)]


def test_documented_keys_are_present(summary):
    s = summary
    assert s["stage"]["fs_hz"] == 10000
    modes = s["stage"]["modes_hz"]
    assert modes == sorted(modes) and len(modes) >= 20
    assert s["stage"]["first_flexible_mode_hz"] == modes[0]
    assert s["identification"]["band_hz"] == [1.0, 150.0]
    assert s["identification"]["P1"]["states"] == 6
    # P2 = P1 + the modes the order search keeps (docs/method.md §7): two states per mode.
    assert s["identification"]["P2"]["states"] == 6 + 2 * s["identification"]["modes"]
    assert s["identification"]["modes"] >= 1
    assert s["identification"]["rigid_rank"] == 3
    for m in ("P1", "P2"):
        assert s["observers"][m]["r"] > 0
        assert s["observers"][m]["states"] == s["identification"][m]["states"] + 1
    for f in (1, 10, 40, 100, 140):
        assert f in s["frequency_response"]["freq_hz"]
    for case in ("constant", "sine_10hz", "sine_140hz"):
        for est in ("rb", "P1", "P2"):
            for k in ("rms_ez", "max_abs_ma", "max_msd"):
                assert s["time_domain"][case][est][k] >= 0
        for m in ("P1", "P2"):
            assert s["time_domain"][case]["d_estimate_rel_error"][m] >= 0


def test_observers_beat_rigid_body_at_low_frequency(summary):
    for f in (1, 10):
        for m in ("P1", "P2"):
            assert at(summary, m, f) < at(summary, "rb", f) / 4, (m, f)


def test_observers_beat_rigid_body_for_constant_and_10hz_disturbances(summary):
    for case in ("constant", "sine_10hz"):
        td = summary["time_domain"][case]
        for m in ("P1", "P2"):
            assert td[m]["rms_ez"] < td["rb"]["rms_ez"] / 4, (case, m)
            assert td[m]["max_abs_ma"] < td["rb"]["max_abs_ma"] / 4, (case, m)


def test_disturbance_estimate_accurate_static_and_10hz_less_so_at_140hz(summary):
    td = summary["time_domain"]
    err = {c: td[c]["d_estimate_rel_error"]["P2"] for c in td}
    assert err["constant"] < 0.2
    assert err["sine_10hz"] < 0.2
    assert err["sine_140hz"] > 2 * max(err["constant"], err["sine_10hz"])


def test_p2_captures_the_first_resonance(summary):
    f_true = summary["stage"]["first_flexible_mode_hz"]
    f_fit = summary["identification"]["P2"]["resonance_hz"]
    assert abs(f_fit - f_true) < 0.01 * f_true
    assert 100 <= f_true <= 140


def test_p2_helps_where_p1_does_not(summary):
    # P1 is worse than the rigid-body estimate somewhere in 40–140 Hz; P2 improves there.
    band = [f for f in summary["frequency_response"]["freq_hz"] if 40 <= f <= 140]
    worse = [f for f in band if at(summary, "P1", f) > at(summary, "rb", f)]
    assert worse, "P1 never worse than rb in 40–140 Hz"
    for f in worse:
        assert at(summary, "P2", f) < at(summary, "P1", f), f


def test_bad_config_is_refused_with_exit_code_2(tmp_path):
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[plate]\nthickness_m = -0.01\n")
    out = tmp_path / "out"
    proc = subprocess.run([POISE, "demo", "--quiet", "--config", str(cfg), "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "thickness_m" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not out.exists()


LOOPS = ("conventional", "P1", "P2")
SCENARIOS = ("constant", "sine_10hz", "sine_140hz", "setpoint")


def test_inferential_control_keys(summary):
    ic = summary["inferential_control"]
    for name in LOOPS + ("P1_dob", "P2_dob", "P1_ff", "P2_ff", "P2_design", "P2_design_dob", "P2_design_ff"):
        loop = ic["loops"][name]
        assert isinstance(loop["stable"], bool)
        for k in ("modulus_margin", "max_abs_pole"):
            assert loop[k] > 0, (name, k)
        for case in SCENARIOS:
            run = ic["runs"][case][name]
            if loop["stable"]:
                assert run["rms_z"] > 0 and run["max_abs_ma"] > 0 and run["rms_z_hat"] > 0, (case, name)
            else:
                assert run["rms_z"] is None and "message" in loop


def test_inferential_p2_loop_is_stable_with_margin(summary):
    loops = summary["inferential_control"]["loops"]
    for name in LOOPS:
        assert loops[name]["stable"] and loops[name]["max_abs_pole"] < 1, name
    assert loops["P2"]["modulus_margin"] >= 0.4
    # The blended loop keeps nearly the conventional loop's margin.
    assert loops["P2"]["modulus_margin"] > 0.9 * loops["conventional"]["modulus_margin"]


def test_inferential_margins_on_both_sides_and_on_the_measured_frf(summary):
    # Issue #25's figures: the P2 loop ≥ 0.4 at the plant input and output, on the true plant and
    # on the demo's measured FRF (P2 outside its band); the d̂-compensated loop's output margin
    # shown as it is, about 0.03, with the sensor direction it amplifies.
    loops = summary["inferential_control"]["loops"]
    for name in LOOPS + ("P1_dob", "P2_dob"):
        loop = loops[name]
        assert loop["modulus_margin_input"] == loop["modulus_margin"], name
        assert 0 < loop["modulus_margin_output"] <= 1.0 + 1e-9, name
        assert 0 < loop["modulus_margin_output_hz"] < 5000, name
        f = loop["frf_check"]
        assert f["resolved"] and f["stable"] == loop["stable"], (name, f["message"])
        assert f["closed_loop_unstable"] == 0, name
        assert f["outside_band"] == "model" and f["band_hz"] == [1.0, 150.0], name
        assert 0 < f["worst_case"]["input"] <= f["modulus_margin_input"], name
    p2 = loops["P2"]
    assert p2["modulus_margin_output"] >= 0.4
    assert p2["frf_check"]["modulus_margin_input"] >= 0.4
    assert p2["frf_check"]["modulus_margin_output"] >= 0.4
    dob = loops["P2_dob"]
    assert 0.01 < dob["modulus_margin_output"] < 0.06
    assert dob["modulus_margin_output"] < dob["modulus_margin_input"] / 4
    assert len(dob["output_direction"]["re"]) == 4
    assert "output_direction" not in p2


def test_inferential_p2_loop_holds_the_poi_under_a_constant_hood_force(summary):
    runs = summary["inferential_control"]["runs"]["constant"]
    for k in ("rms_z", "max_abs_ma"):
        assert runs["P2"][k] <= runs["conventional"][k] / 10, k


def test_inferential_10hz_servo_error_needs_the_disturbance_compensation(summary):
    # At 10 Hz the conventional loop's POI error is the rigid-body servo error (µm), which ẑ
    # feedback with unchanged controllers leaves; cancelling d̂ halves it (docs/method.md §8).
    runs = summary["inferential_control"]["runs"]["sine_10hz"]
    conv = runs["conventional"]["rms_z"]
    assert conv > 1e-6
    assert runs["P2"]["rms_z"] < conv
    assert runs["P2_dob"]["rms_z"] <= conv / 2
    assert summary["inferential_control"]["loops"]["P2_dob"]["stable"]


def test_inferential_feedforward_removes_the_servo_lag_of_the_move(summary):
    # Issue #26, item 1: the 2 µm third-order move with acceleration feedforward from the
    # identified rigid body, on the true plant: ≤ 1/10 of the 23.9 nm without it (measured
    # 0.54 nm, docs/method.md §8); the residual the feedback sees (ẑ − r_z) reported beside it.
    ic = summary["inferential_control"]
    runs = ic["runs"]["setpoint"]
    for name in ("P1", "P2"):
        ff, plain = runs[name + "_ff"], runs[name]
        assert plain["rms_z"] > 20e-9, name
        assert ff["rms_z"] <= 23.9e-9 / 10 / 2, (name, ff)
        assert 0 < ff["rms_z_hat"] < plain["rms_z_hat"] / 10, (name, ff)
        # Feedforward acts outside the loop: the same poles and margins as without it.
        loop, base = ic["loops"][name + "_ff"], ic["loops"][name]
        assert loop["stable"] and loop["max_abs_pole"] == pytest.approx(base["max_abs_pole"], rel=1e-9)
        for k in ("modulus_margin_input", "modulus_margin_output"):
            assert loop[k] == pytest.approx(base[k], rel=1e-9), (name, k)
        f = loop["feedforward"]
        # The identified mass is the true 12.5 kg to well within 0.1 %.
        assert f["mass_kg"] == pytest.approx(f["true_mass_kg"], rel=1e-3), (name, f)
        assert f["gain_relative_error"] < 1e-3 and len(f["gain"]) == 4, (name, f)
        assert f["a_ref_shift_s"] == pytest.approx(0.5e-4), f
        # Away from the move the feedforward does nothing.
        assert ic["runs"]["constant"][name + "_ff"]["rms_z"] == pytest.approx(
            ic["runs"]["constant"][name]["rms_z"], rel=1e-9)


def test_inferential_designed_loop_meets_the_issue_figures_on_the_true_plant(summary):
    # Issue #26, items 2 and 4: the controllers designed for the loop on ẑ of P2 (on P2's model,
    # docs/method.md §8), checked on the true plant: the 10 Hz hood force's POI error at most 1/2
    # of the conventional loop's with modulus margins ≥ 0.4 at the plant input and output (also
    # on the measured FRF), the constant force at most 1/10, 140 Hz no more than 1.1×, and the
    # 2 µm move with feedforward at most 1/10 of 23.9 nm.
    ic = summary["inferential_control"]
    runs, loops = ic["runs"], ic["loops"]
    for name in ("P2_design", "P2_design_dob", "P2_design_ff"):
        loop = loops[name]
        assert loop["stable"], name
        assert loop["modulus_margin_input"] >= 0.4 and loop["modulus_margin_output"] >= 0.4, name
        f = loop["frf_check"]
        assert f["stable"] and f["modulus_margin_input"] >= 0.4 and f["modulus_margin_output"] >= 0.4, name
        assert min(f["worst_case"]["input"], f["worst_case"]["output"]) >= 0.4, (name, f["worst_case"])
        assert runs["sine_10hz"][name]["rms_z"] <= runs["sine_10hz"]["conventional"]["rms_z"] / 2, name
        assert runs["constant"][name]["rms_z"] <= runs["constant"]["conventional"]["rms_z"] / 10, name
        assert runs["sine_140hz"][name]["rms_z"] <= 1.1 * runs["sine_140hz"]["conventional"]["rms_z"], name
    assert runs["setpoint"]["P2_design_ff"]["rms_z"] <= 23.9e-9 / 10
    d = loops["P2_design"]["design"]
    assert d["status"] == "met" and d["spec"]["target_ratio"] == 0.45 and d["spec"]["modulus_margin"] == 0.45
    assert d["model"]["target_ratio"] <= 0.45
    assert min(d["model"]["modulus_margin_input"], d["model"]["modulus_margin_output"]) >= 0.45
    assert d["baseline_model"]["target_ratio"] > 0.9  # ẑ feedback with the old controllers leaves it
    assert [s["dof"] for s in d["shapes"]] == ["heave", "roll", "pitch"]
    assert d["evaluations"] <= 400


def test_inferential_sized_compensation_keeps_both_margins(summary):
    # Issue #26, item 3: d̂ compensation sized to keep the margins (its gain, not all of d̂) adds
    # rejection at 10 Hz to the designed loop; the full cancellation's output margin is the
    # P2_dob loop's (about 0.03).
    ic = summary["inferential_control"]
    loops, runs = ic["loops"], ic["runs"]
    c = loops["P2_design_dob"]["compensation"]
    assert c["status"] == "met" and 0 < c["gain"] < 1 and c["corner_hz"] in (20.0, 30.0, 50.0)
    assert min(c["model"]["modulus_margin_input"], c["model"]["modulus_margin_output"]) >= 0.42
    assert runs["sine_10hz"]["P2_design_dob"]["rms_z"] < runs["sine_10hz"]["P2_design"]["rms_z"]
    assert loops["P2_dob"]["modulus_margin_output"] < 0.1 < 0.4 <= loops["P2_design_dob"]["modulus_margin_output"]
