"""Inferential control from Python: the controller of the default stage's loop with an observer
on its true plant, its stability, a constant hood force, the study's summary and the controller
file."""
import numpy as np
import pytest

import poise


@pytest.fixture(scope="module")
def setup():
    stage = poise.Stage()
    fb = poise.DofFeedback.from_stage(stage)
    plant = stage.standard_plant()["system"]
    tuning = poise.ObserverTuning()
    tuning.r = 1e-22
    design = poise.design_observer(plant, poise.DisturbanceModel.integrator(1), tuning, fb.ts)
    return stage, fb, poise.c2d(plant, fb.ts), design


def test_controller_channels_and_stability(setup):
    stage, fb, plant_d, design = setup
    k = poise.inferential_controller(fb, design, poise.InferentialOptions(blend_hz=20.0))
    assert [c.group for c in k.inputs] == ["y"] * stage.ny + ["r"]
    assert [c.group for c in k.outputs] == ["u"] * stage.nu + ["z_hat"]
    grid = poise.margin_grid(fb.ts, stage.modes_hz(), stage.damping[3:])
    s = poise.loop_stability(plant_d, k, grid)
    assert s.stable and s.max_abs_pole < 1
    assert s.modulus_margin == pytest.approx(1 / np.max(s.sensitivity_max))
    with pytest.raises(ValueError, match="blend_hz"):
        poise.InferentialOptions(blend_hz=-1.0)


def test_constant_hood_force_conventional_against_inferential(setup):
    stage, fb, plant_d, design = setup
    runs = {}
    for name, obs in (("conventional", None), ("P", design)):
        loop = poise.close_inferential_loop(plant_d, poise.inferential_controller(fb, obs))
        runs[name] = poise.run_inferential(loop, constant_n=1.0, num_samples=10000, sensor_noise_m=0.0,
                                           transient=8000, window=100)
    assert runs["conventional"].rms_z > 1e-7  # the local deformation under 1 N
    assert runs["P"].rms_z < 1e-3 * runs["conventional"].rms_z


def test_study_summary_has_the_demo_keys(setup):
    stage, fb, plant_d, design = setup
    o = poise.InferentialStudyOptions()
    o.run_s, o.transient_s, o.with_compensation, o.with_design = 1.2, 0.8, False, False
    study = poise.study_inferential_control(stage, [("exact", design)], o)
    s = study.summary()
    assert set(s["loops"]) == {"conventional", "exact", "exact_ff"}
    assert set(s["runs"]) == {"constant", "sine_10hz", "sine_140hz", "setpoint"}
    assert s["runs"]["constant"]["exact"]["rms_z"] < s["runs"]["constant"]["conventional"]["rms_z"] / 10
    assert study.loop("exact").stability.stable
    # The feedforward from the exact model: the true gain, the move's servo lag gone, the
    # margins of the loop without it.
    ff = s["loops"]["exact_ff"]
    assert ff["feedforward"]["gain_relative_error"] < 1e-6
    assert ff["feedforward"]["mass_kg"] == pytest.approx(stage.mass_kg, rel=1e-6)
    assert ff["modulus_margin_input"] == pytest.approx(s["loops"]["exact"]["modulus_margin_input"])
    setpoint = s["runs"]["setpoint"]
    assert setpoint["exact_ff"]["rms_z"] < setpoint["exact"]["rms_z"] / 10
    o.with_feedforward = False
    assert "exact_ff" not in poise.study_inferential_control(stage, [("exact", design)], o).summary()["loops"]


def test_feedforward_gain_is_the_true_mass_map(setup):
    stage, fb, plant_d, design = setup
    k = poise.acceleration_feedforward_gain(fb, design)
    m_inv = poise.rigid_body_mass_inverse(stage.standard_plant()["system"].select("u", "y"))
    M = stage.rigid_mass_matrix()
    np.testing.assert_allclose(poise.controlled_mass_matrix(fb, m_inv), M, rtol=0, atol=1e-7 * np.linalg.norm(M))
    np.testing.assert_allclose(k, fb.A @ stage.rigid_mass_matrix()[:, 0], rtol=1e-7)
    kf = poise.inferential_controller_u(fb, design, poise.InferentialOptions(blend_hz=20.0, acceleration_feedforward=k))
    assert [c.name for c in kf.inputs][-2:] == ["r_z", "a_ref"]


def test_controller_file_round_trip(setup, tmp_path):
    stage, fb, plant_d, design = setup
    k = poise.inferential_controller_u(fb, design)
    for ext in ("json", "mat"):
        poise.save_controller(str(tmp_path / ("k." + ext)), k)
        back = poise.load_controller(str(tmp_path / ("k." + ext)))
        np.testing.assert_array_equal(back.A, k.A)
        np.testing.assert_array_equal(back.D, k.D)
    poise.save_controller(str(tmp_path / "k.h"), k)
    assert "k_step(double state[]" in (tmp_path / "k.h").read_text()


def test_designed_loop_from_python_keeps_the_notches_and_refuses_a_bad_spec(setup):
    stage, fb, plant_d, design = setup
    spec = poise.InferentialDesignSpec()
    spec.max_evaluations = 20  # a short search: the binding, not the design (src/control tests)
    d = poise.design_inferential_loop(stage, design, poise.InferentialOptions(blend_hz=20.0), spec)
    assert d.evaluations == 20 and d.status in ("met", "not met")
    assert [s.notch_hz for s in d.shapes] == list(stage.notch_hz)
    assert len(d.feedback.controllers) == 3
    # The figures are those of the loop built from the shapes, on the observer's model.
    assert 0 < d.model.target_ratio and d.model.stability.modulus_margin > 0
    spec.target_hz = -1.0
    with pytest.raises(ValueError, match="design.target_hz"):
        poise.design_inferential_loop(stage, design, poise.InferentialOptions(blend_hz=20.0), spec)


def test_loop_check_on_a_measured_frf(setup):
    """The inferential loop checked on the stage's measured FRF (poise check): stable, and its
    margins on the FRF's lines near the true plant's (the plant above the band is the mass line,
    so the lines decide); a controller with its sign flipped is unstable on the same FRF."""
    stage, fb, plant_d, design = setup
    ms = poise.design_multisine(fs_hz=10000, f0_hz=1, f_max_hz=150)
    opt = poise.ExperimentOptions()
    opt.periods = 4
    opt.transient_periods = 2
    frf = poise.estimate_frf(poise.run_identification_experiments(stage, ms, opt))
    k = poise.inferential_controller_u(fb, design)
    check = poise.check_loop_on_frf(frf, k)
    assert check.resolved and check.stable, check.message
    assert check.has_bounds and 0 < check.worst_input <= check.margins.modulus_margin
    truth = poise.loop_stability(plant_d, poise.inferential_controller(fb, design), poise.margin_grid(fb.ts, stage.modes_hz(), stage.damping[3:]))
    # Measured: input 0.127 on the FRF against 0.122 (at the 117.7 Hz mode), output 0.4986 both.
    assert check.margins.modulus_margin == pytest.approx(truth.modulus_margin, rel=0.1)
    assert check.margins.modulus_margin_output == pytest.approx(truth.modulus_margin_output, rel=0.02)
    # The controller with its sign flipped (positive feedback) is unstable on the same FRF.
    flipped = poise.StateSpace(k.A, k.B, -k.C, -k.D, k.dt, k.input_labels, k.output_labels,
                               [c.group for c in k.inputs], [c.group for c in k.outputs])
    bad = poise.check_loop_on_frf(frf, flipped)
    assert bad.resolved and not bad.stable and bad.closed_loop_unstable > 0, bad.message
    opts = poise.FrfCheckOptions()
    opts.frf_name = "lab.frf"
    with pytest.raises(ValueError, match="lab.frf"):
        poise.check_loop_on_frf(frf, flipped.select("y", "u").subsystem([0, 1], [0, 1, 2, 3]), None, opts)
