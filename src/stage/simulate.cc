// Closed-loop simulation of the stage (see simulate.h). The plant advances mode by mode with
// the exact ZOH 2×2 blocks, so a step costs O(n_modes·(n_inputs + n_outputs)), not O(n²).
#include "poise/stage/simulate.h"

#include <cmath>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "poise/core/error.h"
#include "modal_zoh.h"

namespace poise {
namespace {

std::string num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

void require_sigma(const std::string& name, double v) {
  if (!(std::isfinite(v) && v >= 0.0)) {
    throw InvalidArgument(name + ": expected ≥ 0, got " + num(v));
  }
}

// One SISO discrete controller per rigid-body DOF, as small dense matrices.
struct DofController {
  Matrix A, B, C;
  double D = 0.0;
  Vector x, xn;
};

}  // namespace

TimeRecord simulate_closed_loop(const Stage& stage, const SimulationScenario& sc) {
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
    POISE_THROW_UNLESS(std::isfinite(s.amplitude_n) && std::isfinite(s.freq_hz) &&
                           std::isfinite(s.phase_rad),
                       "disturbance.sines[" + std::to_string(i) + "]: expected finite values");
  }
  POISE_THROW_UNLESS(sc.period >= 0, "period: expected ≥ 0, got " + std::to_string(sc.period));
  const Index nu = stage.nu(), ny = stage.ny();
  const bool excited = sc.excitation.size() > 0;
  if (excited) {
    require_shape("excitation", sc.excitation, N, 1);
    require_finite("excitation", sc.excitation);
    POISE_THROW_UNLESS(sc.excited_input >= 0 && sc.excited_input <= nu,
                       "excited_input: expected in [0, " + std::to_string(nu) + "] (u1..u" +
                           std::to_string(nu) + ", then d), got " +
                           std::to_string(sc.excited_input));
  }

  const StageConfig& cfg = stage.config();
  const double ts = 1.0 / cfg.fs_hz;
  const Index nm = stage.omega_rad_s().size();

  // Plant: per-mode ZOH coefficients (structure of arrays), input and output shapes.
  Vector a11(nm), a12(nm), a21(nm), a22(nm), g1(nm), g2(nm);
  for (Index i = 0; i < nm; ++i) {
    const ModalZoh z = modal_zoh(stage.omega_rad_s()(i), stage.damping()(i), ts);
    a11(i) = z.Phi(0, 0);
    a12(i) = z.Phi(0, 1);
    a21(i) = z.Phi(1, 0);
    a22(i) = z.Phi(1, 1);
    g1(i) = z.Gamma(0);
    g2(i) = z.Gamma(1);
  }
  Matrix Bin(nm, nu + 1);   // modal force = Bin · [u; d]
  for (Index j = 0; j < nu; ++j) Bin.col(j) = stage.mode_shapes_at(cfg.actuators[j]);
  Bin.col(nu) = stage.mode_shapes_at(cfg.disturbance);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Cout(ny + 1, nm);
  for (Index j = 0; j < ny; ++j) Cout.row(j) = stage.mode_shapes_at(cfg.sensors[j]).transpose();
  Cout.row(ny) = stage.mode_shapes_at(cfg.poi).transpose();

  // Controller: e_dof = S e, u = A_dec · u_dof.
  const Matrix S = stage.sensor_to_dof();
  const Matrix Adec = stage.dof_to_actuator();
  std::vector<DofController> ctl(3);
  for (Index j = 0; j < 3; ++j) {
    const StateSpace c = stage.dof_controller(j);
    ctl[j].A = c.A();
    ctl[j].B = c.B();
    ctl[j].C = c.C();
    ctl[j].D = c.D()(0, 0);
    ctl[j].x = Vector::Zero(c.num_states());
    ctl[j].xn = ctl[j].x;
  }

  TimeRecord rec;
  rec.fs_hz = cfg.fs_hz;
  rec.period = sc.period;
  if (excited) rec.excited = sc.excited_input;
  rec.r = excited ? sc.excitation : Matrix::Zero(N, 1);
  rec.u.resize(N, nu);
  rec.y.resize(N, ny);
  rec.z.resize(N, 1);
  rec.d.resize(N, 1);
  rec.u_channels = make_channels("u", nu, "u");
  rec.y_channels = make_channels("y", ny, "y");
  rec.z_channels = make_channels("z", 1, "z");
  rec.d_channels = make_channels("d", 1, "d");

  std::mt19937_64 gen(sc.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const double rw_step = std::sqrt(sc.disturbance.random_walk_intensity * ts);
  double random_walk = 0.0;

  // Flat arrays for the inner loop: small dynamic Eigen products cost more in call overhead
  // than in arithmetic at these sizes.
  const Index no = ny + 1, ni = nu + 1;
  std::vector<double> q(nm, 0.0), v(nm, 0.0), f(nm), out(no), e(ny), edof(3), udof(3),
      uc(nu), u_prev(nu, 0.0), ua(nu), input(ni);
  std::vector<double> cout_rm(Cout.data(), Cout.data() + Cout.size());  // row-major no×nm
  std::vector<double> bin_cm(Bin.data(), Bin.data() + Bin.size());      // col-major nm×ni
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> S_rm = S;
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> A_rm = Adec;
  struct FlatCtl {
    Index n;
    std::vector<double> A, B, C, x, xn;  // A row-major
    double D;
  };
  std::vector<FlatCtl> fc;
  for (const DofController& c : ctl) {
    FlatCtl x;
    x.n = c.A.rows();
    const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Arm = c.A;
    x.A.assign(Arm.data(), Arm.data() + Arm.size());
    x.B.assign(c.B.data(), c.B.data() + c.B.size());
    x.C.assign(c.C.data(), c.C.data() + c.C.size());
    x.x.assign(x.n, 0.0);
    x.xn.assign(x.n, 0.0);
    x.D = c.D;
    fc.push_back(std::move(x));
  }
  const double* pa11 = a11.data(); const double* pa12 = a12.data();
  const double* pa21 = a21.data(); const double* pa22 = a22.data();
  const double* pg1 = g1.data(); const double* pg2 = g2.data();
  const bool delay = cfg.computational_delay;
  double* yk = rec.y.data();
  double* uk = rec.u.data();
  for (Index k = 0; k < N; ++k) {
    const double t = static_cast<double>(k) * ts;
    for (Index j = 0; j < no; ++j) {  // sensor positions and the POI
      const double* c = cout_rm.data() + j * nm;
      double acc = 0.0;
      for (Index i = 0; i < nm; ++i) acc += c[i] * q[i];
      out[j] = acc;
    }
    for (Index j = 0; j < ny; ++j) {
      double yj = out[j];
      if (sc.sensor_noise_m > 0.0) yj += sc.sensor_noise_m * normal(gen);
      yk[k + j * N] = yj;
      e[j] = -yj;  // r = 0
    }
    double zk = out[ny];
    if (sc.z_sensor_noise_m > 0.0) zk += sc.z_sensor_noise_m * normal(gen);
    rec.z(k, 0) = zk;

    // Controller: e_dof = S e; u_dof_j = C_j x_j + D_j e_dof_j; x_j ← A_j x_j + B_j e_dof_j.
    for (Index j = 0; j < 3; ++j) {
      double acc = 0.0;
      for (Index i = 0; i < ny; ++i) acc += S_rm(j, i) * e[i];
      edof[j] = acc;
    }
    for (Index j = 0; j < 3; ++j) {
      FlatCtl& c = fc[j];
      double uj = c.D * edof[j];
      for (Index i = 0; i < c.n; ++i) uj += c.C[i] * c.x[i];
      udof[j] = uj;
      for (Index r = 0; r < c.n; ++r) {
        double acc = c.B[r] * edof[j];
        const double* ar = c.A.data() + r * c.n;
        for (Index i = 0; i < c.n; ++i) acc += ar[i] * c.x[i];
        c.xn[r] = acc;
      }
      c.x.swap(c.xn);
    }
    for (Index j = 0; j < nu; ++j) {
      uc[j] = A_rm(j, 0) * udof[0] + A_rm(j, 1) * udof[1] + A_rm(j, 2) * udof[2];
    }
    if (delay) {
      ua = u_prev;
      u_prev = uc;
    } else {
      ua = uc;
    }
    double dk = sc.disturbance.constant_n + random_walk;
    for (const Sinusoid& s : sc.disturbance.sines) {
      dk += s.amplitude_n * std::sin(2.0 * M_PI * s.freq_hz * t + s.phase_rad);
    }
    if (excited) {
      if (sc.excited_input < nu) {
        ua[sc.excited_input] += sc.excitation(k, 0);
      } else {
        dk += sc.excitation(k, 0);
      }
    }
    for (Index j = 0; j < nu; ++j) uk[k + j * N] = ua[j];
    rec.d(k, 0) = dk;
    if (rw_step > 0.0) random_walk += rw_step * normal(gen);

    for (Index j = 0; j < nu; ++j) input[j] = ua[j];
    if (sc.actuator_noise_n > 0.0) {
      for (Index j = 0; j < nu; ++j) input[j] += sc.actuator_noise_n * normal(gen);
    }
    input[nu] = dk;
    // Modal forces f = Bin·[u; d], then the exact ZOH step of every modal block.
    for (Index i = 0; i < nm; ++i) f[i] = 0.0;
    for (Index j = 0; j < ni; ++j) {
      const double* b = bin_cm.data() + j * nm;
      const double w = input[j];
      for (Index i = 0; i < nm; ++i) f[i] += b[i] * w;
    }
    for (Index i = 0; i < nm; ++i) {
      const double qi = q[i], vi = v[i];
      q[i] = pa11[i] * qi + pa12[i] * vi + pg1[i] * f[i];
      v[i] = pa21[i] * qi + pa22[i] * vi + pg2[i] * f[i];
    }
  }
  return rec;
}

}  // namespace poise
