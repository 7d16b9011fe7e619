/// @file
/// The augmented disturbance observer of section 4 of [1] (docs/method.md §4): a Luenberger
/// observer on a standard plant P̃ augmented with a model of the disturbance, with the gain of a
/// Kalman filter tuned by one knob r.
///
/// Disturbance model (9): d = H e, realized as x_a' = A_a x_a + B_a d*, d = C_a x_a + D_a d*
/// with d* white noise of intensity Q. The augmented plant (12) has the state [x; x_a]:
///
///     [x ]'   [Ã  B̃d C_a] [x ]   [B̃u]     [B̃d D_a]
///     [x_a]  = [0  A_a    ] [x_a] + [0 ] u + [B_a   ] d*,
///     y = [C̃y  D̃yd C_a] [x; x_a] + D̃yu u,   z = [C̃z  D̃zd C_a] [x; x_a] + D̃zu u,
///     d = [0  C_a] [x; x_a].
///
/// Gain (13)–(14): 0 = X Aᵀ + A X − X C̃yᵀ R⁻¹ C̃y X + Qn, L = X C̃yᵀ R⁻¹, with
/// Qn = B̃d,aug Q B̃d,augᵀ + Q_s and Q_s = B̃u,aug q_s B̃u,augᵀ (actuator force noise of intensity
/// q_s). Q_s is needed: one disturbance force cannot drive the three rigid-body double
/// integrators, so (A, Qn^{1/2}) with noise on d alone is not stabilizable and (13) has no
/// stabilizing solution.
///
/// Discrete implementation (what runs at the sample rate): the augmented model is discretized
/// with a zero-order hold at Ts; the process noise covariance is Qd = ∫₀^Ts e^{Aτ} Qn e^{Aᵀτ} dτ
/// (Van Loan), the sensor noise covariance Rd = R/Ts; the filter DARE gives the a-priori
/// covariance P and the current-estimator gain M = P C̃yᵀ (C̃y P C̃yᵀ + Rd)⁻¹. With u(k−1) the
/// input held over [t_{k−1}, t_k) and y(k) the sensors sampled at t_k:
///
///     x̂⁻(k) = Ad x̂(k−1) + Bd u(k−1)                         (predict)
///     x̂(k)  = x̂⁻(k) + M (y(k) − C̃y x̂⁻(k) − D̃yu u(k−1))       (correct with the current y)
///     ẑ(k)  = C̃z x̂(k) + D̃zu u(k−1),   d̂(k) = C_d x̂(k).
///
/// The feedthrough of a fitted compliance acts on the held input u(k−1): the sampled plant has
/// no instantaneous path from u(k), which is computed from y(k).
///
/// [1] Inferential motion control with a disturbance observer for a prototype wafer stage
///     (IFAC paper restated in docs/method.md).
#pragma once

#include <memory>
#include <span>
#include <string>

#include "poise/core/standard_plant.h"
#include "poise/linalg/riccati.h"

namespace poise {

/// The shaping filter H of the disturbance, d = H d* (9), for all nd disturbance channels.
struct DisturbanceModel {
  /// @var Aa
  /// na×na: A_a, the state matrix of the filter.
  /// @var Ba
  /// na×nw: B_a, from the noise d* to the filter state.
  /// @var Ca
  /// nd×na: C_a, from the filter state to d.
  Matrix Aa, Ba, Ca, Da;  ///< Da (nd×nw): D_a, the direct path from d* to d
  std::string kind;       ///< "integrator", "double integrator", "resonator", "low-pass", "custom"

  /// A random walk per channel (the paper's choice): A_a = 0, B_a = C_a = I, D_a = 0.
  static DisturbanceModel integrator(Index nd);
  /// Two integrators per channel: a ramp-like disturbance.
  static DisturbanceModel double_integrator(Index nd);
  /// A lightly damped resonator per channel at @p freq_hz: a disturbance near that frequency.
  static DisturbanceModel resonator(Index nd, double freq_hz, double damping = 0.01);
  /// A first-order low-pass per channel with corner @p freq_hz (a coloured, bounded disturbance).
  static DisturbanceModel low_pass(Index nd, double freq_hz);
  /// Any LTI filter (continuous): inputs d* (nw), outputs d (nd).
  static DisturbanceModel custom(const Matrix& Aa, const Matrix& Ba, const Matrix& Ca,
                                 const Matrix& Da);
  Index num_states() const { return Aa.rows(); }        ///< na, the size of x_a
  Index num_noise_inputs() const { return Ba.cols(); }  ///< nw, the size of d*
  Index num_disturbances() const { return Ca.rows(); }  ///< nd, the size of d
  /// Throws InvalidArgument naming the matrix when the blocks do not fit together.
  void validate() const;
};

/// The tuning: noise intensities of the Kalman design (continuous-time, SI units).
struct ObserverTuning {
  /// r: sensor noise intensity (m²·s), R = r·I. 1 nm white noise sampled at 10 kHz is
  /// r = σ² Ts = 1e-22 m²·s. Lower r: higher gain.
  double r = 1e-22;
  /// Optional full R (ny×ny, symmetric positive definite); overrides r when non-empty.
  Matrix R;
  /// Q: intensity of d* (nw×nw); default (empty): q·I with q below.
  Matrix Q;
  double q = 1.0;  ///< N²/s for the integrator model: a random walk of 1 N/√s
  /// q_s: intensity of white actuator force noise (N²·s) per actuator, Q_s = B̃u q_s B̃uᵀ.
  /// Must be > 0 for a stabilizing solution when the disturbance cannot drive all modes.
  double q_s = 1e-8;
  /// Throws InvalidArgument for r ≤ 0, q < 0, q_s < 0, wrong sizes.
  void validate(Index ny, Index nw) const;
  /// The intensity of d* (nw×nw): Q when given, else q·I.
  Matrix q_matrix(Index nw) const { return Q.size() ? Q : Matrix(q * Matrix::Identity(nw, nw)); }
};

/// The augmented plant of (12).
struct AugmentedPlant {
  /// @var A
  /// n×n (n = nx + na): [Ã  B̃d C_a; 0  A_a].
  /// @var Bu
  /// n×nu: from u, [B̃u; 0].
  /// @var Bw
  /// n×nw: from d*, [B̃d D_a; B_a].
  /// @var Cy
  /// ny×n: to the sensors y, [C̃y  D̃yd C_a].
  /// @var Cz
  /// nz×n: to the performance outputs z, [C̃z  D̃zd C_a].
  /// @var Cd
  /// nd×n: to the disturbance, d = Cd [x; x_a] = [0  C_a] [x; x_a].
  /// @var Dyu
  /// ny×nu: D̃yu, from u to y.
  Matrix A, Bu, Bw, Cy, Cz, Cd, Dyu, Dzu;  ///< Dzu (nz×nu): D̃zu, from u to z
  /// @var nx
  /// Number of plant states x.
  Index nx = 0, na = 0;  ///< number of disturbance-model states x_a
};

/// Builds (12) from a continuous standard plant and a disturbance model with
/// model.num_disturbances() == plant.nd(). Throws InvalidArgument otherwise.
AugmentedPlant augment(const StandardPlant& plant, const DisturbanceModel& model);

/// How an observer design ended.
enum class ObserverStatus {
  kSuccess,          ///< gains found and the observer poles checked stable
  kNotDetectable,    ///< a mode of the augmented pair (A, C̃y) cannot be seen from y
  kNotStabilizable,  ///< the noise does not reach a marginal mode (q_s = 0?)
  kRiccatiFailure,   ///< the Riccati solver failed (see message)
};

/// An immutable observer design: the continuous gain (13)–(14) and its discrete
/// current-estimator twin at the sample time ts.
struct ObserverDesign {
  ObserverStatus status = ObserverStatus::kRiccatiFailure;  ///< how the design ended
  std::string message;                                      ///< why it failed, or "" on success
  AugmentedPlant plant;                                     ///< continuous augmented model
  ObserverTuning tuning;                                    ///< the tuning it was designed with
  DisturbanceModel disturbance;  ///< the disturbance model it was designed with
  // Continuous design.
  Matrix X;            ///< CARE solution (error covariance)
  Matrix L;            ///< continuous gain, n×ny
  CVector poles;       ///< eig(A − L C̃y)
  RiccatiResult care;  ///< the dual CARE solve that gave X and L
  // Discrete design (ts > 0).
  double ts = 0.0;  ///< sample time (s); 0: continuous design only
  /// @var Ad
  /// n×n: the ZOH state matrix e^{A Ts} of the augmented plant.
  /// @var Bud
  /// n×nu: the ZOH input matrix from u (Bd).
  Matrix Ad, Bud, Qd;  ///< Qd (n×n): process noise covariance ∫₀^Ts e^{Aτ} Qn e^{Aᵀτ} dτ
  Matrix P;            ///< a-priori covariance (DARE)
  Matrix M;            ///< current-estimator gain, n×ny
  CVector discrete_poles;  ///< eig(Ad − Ad M C̃y)
  RiccatiResult dare;      ///< the dual DARE solve that gave P
  bool ok() const { return status == ObserverStatus::kSuccess; }  ///< status is kSuccess
  Index num_states() const { return plant.A.rows(); }             ///< n = nx + na
  Index nu() const { return plant.Bu.cols(); }                    ///< actuator inputs
  Index ny() const { return plant.Cy.rows(); }                    ///< sensors
  Index nz() const { return plant.Cz.rows(); }                    ///< performance outputs
  Index nd() const { return plant.Cd.rows(); }                    ///< disturbance channels
};

/// Designs the observer (continuous and, for ts > 0, discrete). Data-dependent failures come
/// back in the status: an undetectable augmentation names the mode (its frequency) and the
/// disturbance channel that no sensor sees. Throws InvalidArgument for caller mistakes (a
/// discrete plant, r ≤ 0, sizes).
ObserverDesign design_observer(const StandardPlant& plant, const DisturbanceModel& model,
                               const ObserverTuning& tuning, double ts);

/// Thrown by observer() when a design failed.
class ObserverDesignError : public ComputationError {
 public:
  using ComputationError::ComputationError;
};
/// design_observer, throwing ObserverDesignError on a failed status.
ObserverDesign observer(const StandardPlant& plant, const DisturbanceModel& model,
                        const ObserverTuning& tuning, double ts);

/// The continuous observer (11) as a StateSpace: inputs [u; y], outputs [ẑ; d̂].
StateSpace continuous_observer_system(const ObserverDesign& design);
/// The discrete current estimator as a StateSpace (ts = design.ts): inputs [u(k−1); y(k)],
/// outputs [ẑ(k); d̂(k)]; its state is x̂(k−1).
StateSpace discrete_observer_system(const ObserverDesign& design);

/// How ObserverRuntime realizes the discrete current estimator.
enum class ObserverRealization {
  kAuto,   ///< modal when its transformation is well conditioned, else dense
  kModal,  ///< the real modal (block-diagonal) form; throws InvalidArgument if unavailable
  kDense,  ///< the folded dense product in the design's coordinates
};

/// The real-time observer: preallocated at construction; step() never allocates.
///
/// The design's estimator is x̂(k) = Φ x̂(k−1) + Γ u(k−1) + M y(k), Φ = (I − M C̃y) Ad,
/// Γ = (I − M C̃y) Bd − M D̃yu, [ẑ(k); d̂(k)] = Co x̂(k) + [D̃zu; 0] u(k−1), Co = [C̃z; C_d]. Its
/// work in these coordinates is n(n + nu + ny) + (nz + nd)n + nz·nu multiply–adds
/// (flops_per_step()).
///
/// Realizations: the modal form keeps x̃ = V⁻¹ x̂ with Φ = V Λ V⁻¹ real block diagonal, so the
/// recursion is element-wise (used when V is well conditioned: κ(V) ≤ 1e6 after scaling the
/// states); the dense form is one folded product [x̂; ẑ; d̂] = K [u(k−1); y(k); x̂(k−1)].
/// docs/method.md §4 gives both with their accuracy; either is deterministic.
class ObserverRuntime {
 public:
  /// Sets up the realization of @p design's discrete estimator and all storage, with x̂ = 0.
  /// Throws InvalidArgument for a failed or continuous design, and for kModal when the modal
  /// form is not available.
  explicit ObserverRuntime(const ObserverDesign& design,
                           ObserverRealization realization = ObserverRealization::kAuto);
  ~ObserverRuntime();
  ObserverRuntime(const ObserverRuntime& other);                 ///< an independent copy
  ObserverRuntime& operator=(const ObserverRuntime& other);      ///< an independent copy
  ObserverRuntime(ObserverRuntime&& other) noexcept;             ///< takes @p other's storage
  ObserverRuntime& operator=(ObserverRuntime&& other) noexcept;  ///< takes @p other's storage

  /// Sets x̂ to @p x0 (empty: zero).
  void reset(const Vector& x0 = Vector());
  /// Sets x̂(k−1) to @p x (num_states() entries, the design's coordinates) without allocating
  /// and without touching the outputs: a scheduled observer hands its estimate from one
  /// position's runtime to the next (poise/observer/scheduled.h). InvalidArgument for a wrong
  /// size.
  void set_state(std::span<const double> x);
  /// One sample: @p u_prev the input held over the last interval (nu), @p y the sensors now
  /// (ny). Updates the estimate; read it with z_hat() and d_hat(). No allocation; wrongly
  /// sized inputs are refused (InvalidArgument) before anything changes.
  void step(std::span<const double> u_prev, std::span<const double> y);
  /// The same for Eigen vectors. A non-contiguous argument (a row of a column-major matrix) is
  /// copied by Eigen::Ref, which allocates: a real-time loop passes contiguous storage.
  void step(const Eigen::Ref<const Vector>& u_prev, const Eigen::Ref<const Vector>& y) {
    step(std::span<const double>(u_prev.data(), static_cast<std::size_t>(u_prev.size())),
         std::span<const double>(y.data(), static_cast<std::size_t>(y.size())));
  }
  /// ẑ(k) of the last step (nz), a view of the runtime's storage (the next step or reset
  /// overwrites it; copy it into a Vector to keep it).
  Eigen::Map<const Vector> z_hat() const { return {outputs_, nz_}; }
  /// d̂(k) of the last step (nd), a view like z_hat().
  Eigen::Map<const Vector> d_hat() const { return {outputs_ + nz_, nd_}; }
  /// x̂(k) in the design's coordinates, derived from the runtime's state on each call (V x̃ for
  /// the modal realization) into storage of the runtime: the reference shows the state of that
  /// call, and concurrent calls on one runtime are not safe.
  const Vector& state() const;

  /// Runs the observer over a record: u (N×nu, u(k) applied over [t_k, t_k+1)), y (N×ny).
  /// Returns [ẑ d̂] (N×(nz+nd)), using u(k−1) at step k (u(−1) = 0).
  Matrix run(const Matrix& u, const Matrix& y);
  /// Multiply–adds of one step in the design's coordinates, the reference of the benchmarks:
  /// n(n + nu + ny) + (nz + nd)n + nz·nu.
  Index flops_per_step() const;
  /// The realization in use (kModal or kDense).
  ObserverRealization realization() const;
  /// Multiply–adds of one step in the realization in use, without the zero padding: for the
  /// modal form n(nu + ny) + n + 2·(complex pairs) + (nz + nd)(n + nu + ny); for the dense form
  /// the same as flops_per_step().
  Index realization_flops_per_step() const;
  /// 2-norm condition number of the modal transformation V (1 for the dense realization).
  double modal_condition_number() const;
  /// The step kernel in use, for diagnostics: its set ("custom (AVX-512)", or "reference" in a
  /// build with POISE_NO_CUSTOM_KERNELS) and its form, e.g. "custom (AVX-512): custom split
  /// modal, n = 9".
  std::string kernel() const;

 private:
  struct Impl;  // the realization's storage and its step kernel (src/observer/runtime.cc)
  std::unique_ptr<Impl> impl_;
  // Where ẑ(k) and d̂(k) lie in impl_'s storage (moves with it), for the inline read-outs.
  const double* outputs_ = nullptr;
  Index nz_ = 0, nd_ = 0;
};

}  // namespace poise
