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
  Matrix Cout(ny + 1, nm);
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
  // than in arithmetic at these sizes. The products are laid out for vector registers: the
  // outputs y and z as one sum of columns of C (rows padded to kW) times the modal positions,
  // over kAcc independent partial sums (the sum of n_modes products is otherwise one chain of
  // dependent additions); each DOF controller with its state padded to kW, A and B as kW-long
  // columns. The compiler vectorizes the fixed-length kW loops.
  constexpr Index kW = 8, kAcc = 4;
  const Index no = ny + 1, ni = nu + 1;
  const Index ob = (no + kW - 1) / kW;                 // kW-row blocks of the outputs
  std::vector<double> cout_cm(static_cast<std::size_t>(ob * kW * nm), 0.0);  // (ob·kW) × nm
  for (Index i = 0; i < nm; ++i)
    for (Index j = 0; j < no; ++j) cout_cm[i * ob * kW + j] = Cout(j, i);
  std::vector<double> q(nm, 0.0), v(nm, 0.0), f(nm), out(ob * kW), e(ny), edof(3), udof(3),
      uc(nu), u_prev(nu, 0.0), ua(nu), input(ni);
  std::vector<double> bin_cm(Bin.data(), Bin.data() + Bin.size());      // col-major nm×ni
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> S_rm = S;
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> A_rm = Adec;
  struct FlatCtl {
    Index n, nb;                   // states, kW-blocks of the padded state
    std::vector<double> A, B, C;   // A column-major (nb·kW) × n, B (nb·kW), C (n)
    std::vector<double> x, xn;     // (nb·kW), the padding stays zero
    double D;
  };
  std::vector<FlatCtl> fc;
  for (const DofController& c : ctl) {
    FlatCtl x;
    x.n = c.A.rows();
    x.nb = (x.n + kW - 1) / kW;
    const Index w = x.nb * kW;
    x.A.assign(static_cast<std::size_t>(w * x.n), 0.0);
    x.B.assign(static_cast<std::size_t>(w), 0.0);
    for (Index i = 0; i < x.n; ++i) {
      for (Index r = 0; r < x.n; ++r) x.A[i * w + r] = c.A(r, i);
      x.B[i] = c.B(i, 0);
    }
    x.C.assign(c.C.data(), c.C.data() + c.C.size());
    x.x.assign(w, 0.0);
    x.xn.assign(w, 0.0);
    x.D = c.D;
    fc.push_back(std::move(x));
  }
  const double* pa11 = a11.data(); const double* pa12 = a12.data();
  const double* pa21 = a21.data(); const double* pa22 = a22.data();
  const double* pg1 = g1.data(); const double* pg2 = g2.data();
  const bool delay = cfg.computational_delay;
  double* yk = rec.y.data();
  double* uk = rec.u.data();

  double* zr = rec.z.data();
  double* dr = rec.d.data();
  const double* exc = excited ? sc.excitation.data() : nullptr;
  for (Index k = 0; k < N; ++k) {
    const double t = static_cast<double>(k) * ts;
    // Sensor positions and the POI: out = Σ_i C(:, i) q_i, the columns over kAcc partial sums
    // (column i into sum i mod kAcc), added in a fixed order.
    for (Index b = 0; b < ob; ++b) {
      double acc[kAcc][kW] = {};
      const double* cb = cout_cm.data() + b * kW;
      const Index stride = ob * kW;
      Index i = 0;
      for (; i + kAcc <= nm; i += kAcc) {
        for (Index a = 0; a < kAcc; ++a) {
          const double* c = cb + (i + a) * stride;
          const double qi = q[i + a];
          for (Index l = 0; l < kW; ++l) acc[a][l] += c[l] * qi;
        }
      }
      for (Index a = 0; i < nm; ++i, ++a) {
        const double* c = cb + i * stride;
        const double qi = q[i];
        for (Index l = 0; l < kW; ++l) acc[a][l] += c[l] * qi;
      }
      for (Index l = 0; l < kW; ++l)
        out[b * kW + l] = (acc[0][l] + acc[1][l]) + (acc[2][l] + acc[3][l]);
    }
    for (Index j = 0; j < ny; ++j) {
      double yj = out[j];
      if (sc.sensor_noise_m > 0.0) yj += sc.sensor_noise_m * normal(gen);
      yk[k + j * N] = yj;
      e[j] = -yj;  // r = 0
    }
    double zk = out[ny];
    if (sc.z_sensor_noise_m > 0.0) zk += sc.z_sensor_noise_m * normal(gen);
    zr[k] = zk;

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
      const Index w = c.nb * kW;
      for (Index b = 0; b < c.nb; ++b) {
        double acc[kW];
        const double* bb = c.B.data() + b * kW;
        for (Index l = 0; l < kW; ++l) acc[l] = bb[l] * edof[j];
        for (Index i = 0; i < c.n; ++i) {
          const double* a = c.A.data() + i * w + b * kW;
          const double xi = c.x[i];
          for (Index l = 0; l < kW; ++l) acc[l] += a[l] * xi;
        }
        for (Index l = 0; l < kW; ++l) c.xn[b * kW + l] = acc[l];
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
        ua[sc.excited_input] += exc[k];
      } else {
        dk += exc[k];
      }
    }
    for (Index j = 0; j < nu; ++j) uk[k + j * N] = ua[j];
    dr[k] = dk;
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
