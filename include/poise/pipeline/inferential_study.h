/// @file
/// The inferential-control study on the virtual stage (docs/method.md §8): the conventional
/// loop and the loops closed on the ẑ of each observer, checked for stability on the true plant
/// and compared in the hood-force and setpoint scenarios by the true POI error z − r_z.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "poise/control/frf_check.h"
#include "poise/control/inferential.h"
#include "poise/control/inferential_design.h"
#include "poise/ident/frf_estimate.h"
#include "poise/observer/observer.h"
#include "poise/stage/stage.h"

namespace poise {

/// Settings of the study; the defaults are those of the demo's time-domain validation.
struct InferentialStudyOptions {
  double disturbance_n = 1.0;    ///< amplitude of the constant and sinusoidal hood forces (N)
  double run_s = 2.0;            ///< length of each run (s)
  double transient_s = 1.0;      ///< left out of the metrics (s): the integral action settles
  double window_s = 0.01;        ///< MA window (s)
  double sensor_noise_m = 1e-9;  ///< σ of every sensor
  std::uint64_t seed = 101;      ///< seed of the sensor noise, the same in every run
  double move_height_m = 2e-6;   ///< the setpoint move of the POI height (m)
  double move_duration_s = 0.1;  ///< its duration (s); it starts at transient_s
  Index margin_points = 1500;    ///< log-spaced points of the modulus-margin grid
  /// The observers' loops: ẑ − ẑ_RB blended in below 20 Hz, so that the loop keeps the
  /// conventional loop's margin at the first flexible mode (docs/method.md §8).
  InferentialOptions loop = {.blend_hz = 20.0};
  /// Also run, per observer, the loop `<name>_dob` that cancels the hood force with d̂
  /// low-passed at 50 Hz: the variant that reaches the 10 Hz figure, at a cost in margin.
  bool with_compensation = true;
  /// The compensated loops' variant: blended as `loop`, d̂ cancelled through a 50 Hz low-pass.
  InferentialOptions compensated = {
      .blend_hz = 20.0, .compensate_disturbance = true, .compensation_hz = 50.0};
  /// Also run, per observer, the loop `<name>_ff`: the loop `loop` with setpoint acceleration
  /// feedforward from the rigid-body part of the observer's model (acceleration_feedforward_gain).
  bool with_feedforward = true;
  /// Also design, per observer, the rigid-body controllers for its loop on ẑ
  /// (design_inferential_loop on the observer's model, starting from the stage's controllers) and
  /// run the loops `<name>_design` (the designed controllers, blended as `loop`),
  /// `<name>_design_dob` (with the d̂ compensation sized by design_compensation) and
  /// `<name>_design_ff` (with the acceleration feedforward).
  bool with_design = true;
  /// The specification of those designs.
  InferentialDesignSpec design;
  /// Throws InvalidArgument naming the setting.
  void validate() const;
};

/// One loop: its controller, its stability on the true plant and its runs (one per scenario,
/// in InferentialStudy::scenarios' order; empty when the loop is unstable, which is not run).
struct InferentialLoopResult {
  std::string name;         ///< "conventional", or the observer's name
  StateSpace controller;    ///< inferential_controller: inputs [y; r_z], outputs [u; ẑ]
  LoopStability stability;  ///< on the true plant; its message also names a failed design
  /// The same controller checked on the measured FRF (check_loop_on_frf), when one was given.
  std::optional<FrfLoopCheck> frf_check;
  std::vector<InferentialRun> runs;  ///< one per scenario; empty when not run
  /// The acceleration feedforward gain k_a (nu entries; empty for a loop without feedforward).
  Vector feedforward_gain;
  /// The model's mass matrix of the controlled coordinates, (S M_inv A)⁻¹ (3 × 3; empty without
  /// feedforward).
  Matrix feedforward_mass;
  /// The design of the controllers, for the designed loops.
  std::optional<InferentialDesign> design;
  /// The sizing of the d̂ compensation, for `<name>_design_dob`.
  std::optional<CompensationDesign> compensation;
};

/// The study's result: its scenarios and every loop's.
struct InferentialStudy {
  std::vector<std::string> scenarios;  ///< "constant", "sine_10hz", "sine_140hz", "setpoint"
  /// conventional first, then the observers, their compensated loops, their feedforward loops,
  /// then per observer its designed loop, designed with d̂ compensation and with feedforward
  std::vector<InferentialLoopResult> loops;
  double ts = 0.0;  ///< sample time (s)
  /// The feedforward gain from the true plant's rigid body (what a perfect model gives).
  Vector true_feedforward_gain;
  /// The true plant's mass matrix of the controlled coordinates, (S M_inv A)⁻¹ (3 × 3).
  Matrix true_mass;
  /// The shift of the a_ref input (feedforward_time_shift_s): (½ + delay) Ts.
  double feedforward_shift_s = 0.0;
  /// Samples left out of the metrics.
  Index transient = 0, window = 0;  ///< MA window (samples)
  /// The loop named @p name; throws InvalidArgument when there is none.
  const InferentialLoopResult& loop(const std::string& name) const;
};

/// Runs the study on @p stage with the observers (discrete designs at the stage's rate) named
/// @p names. An observer whose design failed gets a loop whose stability message says so.
/// With @p frf (the measured FRF of the stage, inputs [u; d], outputs [y; z]) every loop is also
/// checked on it (check_loop_on_frf), with @p frf_model (may be null) outside its band.
InferentialStudy study_inferential_control(const Stage& stage,
                                           const std::vector<const ObserverDesign*>& observers,
                                           const std::vector<std::string>& names,
                                           const InferentialStudyOptions& options = {},
                                           const FrfEstimate* frf = nullptr,
                                           const StandardPlant* frf_model = nullptr);

}  // namespace poise
