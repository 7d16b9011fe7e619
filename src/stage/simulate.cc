// Closed-loop simulation of the stage (see simulate.h). The plant advances mode by mode with
// the exact ZOH 2×2 blocks, so a step costs O(n_modes·(n_inputs + n_outputs)), not O(n²).
#include "poise/stage/simulate.h"

#include <algorithm>
#include <boost/random/normal_distribution.hpp>
#include <cmath>
#include <cstdint>
#include <random>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include "closed_loop.h"
#include "memory_advice.h"
#include "modal_zoh.h"
#include "poise/core/error.h"
#include "poise/core/format.h"

namespace poise {
namespace {

void require_sigma(const std::string& name, double v) {
  if (!(std::isfinite(v) && v >= 0.0)) {
    throw InvalidArgument(name + ": expected ≥ 0, got " + format_number(v));
  }
}

// The scenario's checks against the stage: every refusal names the field.
void check_scenario(const Stage& stage, const SimulationScenario& sc) {
  const Index N = sc.num_samples;
  POISE_THROW_UNLESS(N > 0, "num_samples: expected > 0, got " + std::to_string(N));
  require_sigma("sensor_noise_m", sc.sensor_noise_m);
  require_sigma("actuator_noise_n", sc.actuator_noise_n);
  require_sigma("z_sensor_noise_m", sc.z_sensor_noise_m);
  require_sigma("disturbance.random_walk_intensity", sc.disturbance.random_walk_intensity);
  POISE_THROW_UNLESS(std::isfinite(sc.disturbance.constant_n),
                     "disturbance.constant_n: expected a finite value");
  for (std::size_t i = 0; i < sc.disturbance.sines.size(); ++i) {
    const Sinusoid& s = sc.disturbance.sines[i];
    POISE_THROW_UNLESS(
        std::isfinite(s.amplitude_n) && std::isfinite(s.freq_hz) && std::isfinite(s.phase_rad),
        "disturbance.sines[" + std::to_string(i) + "]: expected finite values");
  }
  POISE_THROW_UNLESS(sc.period >= 0, "period: expected ≥ 0, got " + std::to_string(sc.period));
  const Index nu = stage.nu();
  if (sc.excitation.size() > 0) {
    require_shape("excitation", sc.excitation, N, 1);
    require_finite("excitation", sc.excitation);
    POISE_THROW_UNLESS(sc.excited_input >= 0 && sc.excited_input <= nu,
                       "excited_input: expected in [0, " + std::to_string(nu) + "] (u1..u" +
                           std::to_string(nu) + ", then d), got " +
                           std::to_string(sc.excited_input));
  }
  if (sc.moving_point.size() > 0) {
    const StageConfig& cfg = stage.config();
    require_shape("moving_point", sc.moving_point, N, 2);
    require_finite("moving_point", sc.moving_point);
    for (Index k = 0; k < N; ++k) {
      const double x = sc.moving_point(k, 0), y = sc.moving_point(k, 1);
      if (!(std::abs(x) <= 0.5 * cfg.length_x_m && std::abs(y) <= 0.5 * cfg.length_y_m)) {
        throw InvalidArgument("moving_point: sample " + std::to_string(k) + ", (" +
                              format_number(x) + ", " + format_number(y) + ") m, is off the plate");
      }
    }
  }
}

// The record's storage and channels, its output buffers faulted in.
TimeRecord empty_record(const Stage& stage, const SimulationScenario& sc) {
  const Index N = sc.num_samples, nu = stage.nu(), ny = stage.ny();
  const bool excited = sc.excitation.size() > 0;
  TimeRecord rec;
  rec.fs_hz = stage.config().fs_hz;
  rec.period = sc.period;
  if (excited) rec.excited = sc.excited_input;
  rec.r = excited ? sc.excitation : Matrix::Zero(N, 1);
  rec.u.resize(N, nu);
  rec.y.resize(N, ny);
  rec.z.resize(N, 1);
  rec.d.resize(N, 1);
  for (Matrix* m : {&rec.u, &rec.y, &rec.z, &rec.d}) stage_internal::prefault(m->data(), m->size());
  rec.u_channels = make_channels("u", nu, "u");
  rec.y_channels = make_channels("y", ny, "y");
  rec.z_channels = make_channels("z", 1, "z");
  rec.d_channels = make_channels("d", 1, "d");
  return rec;
}

// The scenario's signals that do not depend on the loop: noise, disturbance and excitation,
// drawn sample by sample in a fixed order (sensors, POI sensor, random walk, actuators).
class ScenarioSignals {
 public:
  ScenarioSignals(const SimulationScenario& sc, Index nu, Index ny, double ts)
      : sc_(sc),
        nu_(nu),
        ts_(ts),
        gen_(sc.seed),
        normal_(0.0, 1.0),
        rw_step_(std::sqrt(sc.disturbance.random_walk_intensity * ts)),
        excited_(sc.excitation.size() > 0),
        noise_(static_cast<std::size_t>(ny), 0.0),
        unoise_(static_cast<std::size_t>(nu), 0.0),
        uexc_(static_cast<std::size_t>(nu), 0.0) {}

  // Sample k's inputs; the pointers in @p in stay valid until the next call.
  EIGEN_ALWAYS_INLINE void draw(Index k, stage_internal::SampleInput& in) {
    const double t = static_cast<double>(k) * ts_;
    for (double& n : noise_)
      n = sc_.sensor_noise_m > 0.0 ? sc_.sensor_noise_m * normal_(gen_) : 0.0;
    in.z_noise = sc_.z_sensor_noise_m > 0.0 ? sc_.z_sensor_noise_m * normal_(gen_) : 0.0;
    double dk = sc_.disturbance.constant_n + random_walk_;
    for (const Sinusoid& sn : sc_.disturbance.sines)
      dk += sn.amplitude_n * std::sin(2.0 * M_PI * sn.freq_hz * t + sn.phase_rad);
    in.u_exc = nullptr;
    if (excited_) {
      if (sc_.excited_input < nu_) {
        uexc_[static_cast<std::size_t>(sc_.excited_input)] = sc_.excitation.data()[k];
        in.u_exc = uexc_.data();
      } else {
        dk += sc_.excitation.data()[k];
      }
    }
    in.d = dk;
    if (rw_step_ > 0.0) random_walk_ += rw_step_ * normal_(gen_);
    in.u_noise = nullptr;
    if (sc_.actuator_noise_n > 0.0) {
      for (double& n : unoise_) n = sc_.actuator_noise_n * normal_(gen_);
      in.u_noise = unoise_.data();
    }
    in.noise = noise_.data();
  }

 private:
  const SimulationScenario& sc_;
  Index nu_;
  double ts_;
  // Boost.Random's normal distribution (the ziggurat method) on the 64-bit Mersenne twister:
  // about half the cost of std::normal_distribution's polar method, which rejects a fifth of
  // its draws.
  std::mt19937_64 gen_;
  boost::random::normal_distribution<double> normal_;
  double rw_step_, random_walk_ = 0.0;
  bool excited_;
  std::vector<double> noise_, unoise_, uexc_;
};

// The loop over the record for kRows padded modes.
template <int kRows>
void run_loop(const Stage& stage, const SimulationScenario& sc,
              const stage_internal::LoopCoefficients& coef, TimeRecord& rec) {
  const Index N = sc.num_samples;
  const bool moving = sc.moving_point.size() > 0;
  stage_internal::ClosedLoop<kRows> loop(coef, moving);
  ScenarioSignals signals(sc, stage.nu(), stage.ny(), 1.0 / stage.config().fs_hz);
  stage_internal::SampleInput in;
  stage_internal::SampleOutput out;
  out.stride = N;  // the record's columns
  for (Index k = 0; k < N; ++k) {
    signals.draw(k, in);
    rec.d(k, 0) = in.d;
    if (moving)
      stage.mode_shapes_at({sc.moving_point(k, 0), sc.moving_point(k, 1)}, loop.hood_shapes());
    out.y = rec.y.data() + k;
    out.u = rec.u.data() + k;
    loop.step(in, out);
    rec.z(k, 0) = out.z;
  }
}

}  // namespace

namespace stage_internal {

LoopCoefficients prepare_loop(const Stage& stage, const PlatePoint& hood, const PlatePoint& poi) {
  const StageConfig& cfg = stage.config();
  const double ts = 1.0 / cfg.fs_hz;
  LoopCoefficients c;
  const Index nm = stage.omega_rad_s().size(), nu = stage.nu(), ny = stage.ny();
  c.nm = nm;
  c.nu = nu;
  c.ny = ny;
  c.nmp = (nm + kW - 1) / kW * kW;
  const Index no = ny + 1 + 3;  // rows of the mode pass: y, z, W q
  c.ob = (no + kW - 1) / kW;
  c.ldc = c.ob * kW;
  // The plant: per-mode ZOH blocks (structure of arrays), input and output shapes.
  c.A11 = c.A12 = c.A21 = c.A22 = c.G1 = c.G2 = AVec::Zero(c.nmp);
  for (Index i = 0; i < nm; ++i) {
    const ModalZoh z = modal_zoh(stage.omega_rad_s()(i), stage.damping()(i), ts);
    c.A11(i) = z.Phi(0, 0);
    c.A12(i) = z.Phi(0, 1);
    c.A21(i) = z.Phi(1, 0);
    c.A22(i) = z.Phi(1, 1);
    c.G1(i) = z.Gamma(0);
    c.G2(i) = z.Gamma(1);
  }
  Matrix Bin(nm, nu + 1);  // modal force = Bin · [u; d]
  for (Index j = 0; j < nu; ++j) Bin.col(j) = stage.mode_shapes_at(cfg.actuators[j]);
  Bin.col(nu) = stage.mode_shapes_at(hood);
  Matrix Cout(ny + 1, nm);
  for (Index j = 0; j < ny; ++j) Cout.row(j) = stage.mode_shapes_at(cfg.sensors[j]).transpose();
  Cout.row(ny) = stage.mode_shapes_at(poi).transpose();
  // The controller: e_dof = S e, u = A_dec · u_dof.
  const Matrix S = stage.sensor_to_dof();
  const Matrix Adec = stage.dof_to_actuator();
  const Matrix Wq = S * Cout.topRows(ny);  // 3 × nm
  c.cext = AVec::Zero(nm * c.ldc);
  for (Index i = 0; i < nm; ++i) {
    for (Index j = 0; j <= ny; ++j) c.cext(i * c.ldc + j) = Cout(j, i);
    for (Index j = 0; j < 3; ++j) c.cext(i * c.ldc + ny + 1 + j) = Wq(j, i);
  }
  const Matrix Gm = Bin.leftCols(nu) * Adec;  // nm × 3
  c.G = AVec::Zero(3 * c.nmp);
  c.Bu = AVec::Zero(nu * c.nmp);
  c.bd = AVec::Zero(c.nmp);
  for (Index j = 0; j < 3; ++j) c.G.segment(j * c.nmp, nm) = Gm.col(j);
  for (Index j = 0; j < nu; ++j) c.Bu.segment(j * c.nmp, nm) = Bin.col(j);
  c.bd.head(nm) = Bin.col(nu);
  for (Index j = 0; j < 3; ++j) {
    const StateSpace k = stage.dof_controller(j);
    FlatController f;
    f.n = k.A().rows();
    f.w = std::max<Index>(kW, (f.n + kW - 1) / kW * kW);
    f.cx_lane = f.n < f.w;
    f.A = AVec::Zero(f.w * f.n);
    f.B = AVec::Zero(f.w);
    for (Index i = 0; i < f.n; ++i) {
      for (Index r = 0; r < f.n; ++r) f.A(i * f.w + r) = k.A()(r, i);
      f.B(i) = k.B()(i, 0);
    }
    if (f.cx_lane) {
      const Matrix CA = k.C() * k.A(), CB = k.C() * k.B();
      for (Index i = 0; i < f.n; ++i) f.A(i * f.w + f.n) = CA(0, i);
      f.B(f.n) = CB(0, 0);
    }
    f.C = k.C().row(0).transpose();
    f.D = k.D()(0, 0);
    c.controllers.push_back(std::move(f));
  }
  c.S = S;
  c.Adec = Adec;
  c.delay = cfg.computational_delay;
  return c;
}

}  // namespace stage_internal

TimeRecord simulate_closed_loop(const Stage& stage, const SimulationScenario& sc) {
  check_scenario(stage, sc);
  const StageConfig& cfg = stage.config();
  const stage_internal::LoopCoefficients coef = stage_internal::prepare_loop(
      stage, sc.disturbance_at.value_or(cfg.disturbance), sc.poi_at.value_or(cfg.poi));
  TimeRecord rec = empty_record(stage, sc);
  using stage_internal::kW;
  switch (coef.nmp / kW) {
    case 1:
      run_loop<kW>(stage, sc, coef, rec);
      break;
    case 2:
      run_loop<2 * kW>(stage, sc, coef, rec);
      break;
    case 3:
      run_loop<3 * kW>(stage, sc, coef, rec);
      break;
    case 4:
      run_loop<4 * kW>(stage, sc, coef, rec);
      break;
    case 5:
      run_loop<5 * kW>(stage, sc, coef, rec);
      break;
    case 6:
      run_loop<6 * kW>(stage, sc, coef, rec);
      break;
    default:
      run_loop<Eigen::Dynamic>(stage, sc, coef, rec);
      break;
  }
  return rec;
}

}  // namespace poise
