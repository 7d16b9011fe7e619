// Closed-loop simulation of the stage (see simulate.h). The plant advances mode by mode with
// the exact ZOH 2×2 blocks, so a step costs O(n_modes·(n_inputs + n_outputs)), not O(n²).
#include "poise/stage/simulate.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include <boost/random/normal_distribution.hpp>

#if defined(__linux__)
#include <sys/mman.h>
#include <unistd.h>
#endif

#include "poise/core/error.h"
#include "poise/core/format.h"
#include "modal_zoh.h"

namespace poise {
namespace {

void require_sigma(const std::string& name, double v) {
  if (!(std::isfinite(v) && v >= 0.0)) {
    throw InvalidArgument(name + ": expected ≥ 0, got " + format_number(v));
  }
}

// Long records: a fresh output buffer is faulted in page by page as the loop first writes it,
// and on virtual machines each 4 KiB fault can cost more than simulating the samples it holds.
// So the buffer's page-aligned interior is populated in one call (MADV_POPULATE_WRITE, Linux
// 5.14), after asking for transparent huge pages on its 2 MiB-aligned part (MADV_HUGEPAGE).
// Both are advice: where unsupported nothing changes.
void prefault(double* data, Index count) {
#if defined(__linux__)
  const auto begin = reinterpret_cast<std::uintptr_t>(data);
  const std::uintptr_t end = begin + static_cast<std::uintptr_t>(count) * sizeof(double);
#if defined(MADV_HUGEPAGE)
  {
    constexpr std::uintptr_t kHuge = std::uintptr_t{1} << 21;
    const std::uintptr_t a = (begin + kHuge - 1) & ~(kHuge - 1), b = end & ~(kHuge - 1);
    if (b > a) madvise(reinterpret_cast<void*>(a), b - a, MADV_HUGEPAGE);
  }
#endif
#if defined(MADV_POPULATE_WRITE)
  {
    const long page = sysconf(_SC_PAGESIZE);
    if (page > 0 && (page & (page - 1)) == 0) {
      const auto kPage = static_cast<std::uintptr_t>(page);
      const std::uintptr_t a = (begin + kPage - 1) & ~(kPage - 1), b = end & ~(kPage - 1);
      if (b > a + 16 * kPage) madvise(reinterpret_cast<void*>(a), b - a, MADV_POPULATE_WRITE);
    }
  }
#endif
#else
  (void)data;
  (void)count;
#endif
}

// One SISO discrete controller per rigid-body DOF, as small dense matrices.
struct DofController {
  Matrix A, B, C;
  double D = 0.0;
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
  const bool moving = sc.moving_point.size() > 0;
  if (moving) {
    require_shape("moving_point", sc.moving_point, N, 2);
    require_finite("moving_point", sc.moving_point);
    for (Index k = 0; k < N; ++k) {
      const double x = sc.moving_point(k, 0), y = sc.moving_point(k, 1);
      if (!(std::abs(x) <= 0.5 * cfg.length_x_m && std::abs(y) <= 0.5 * cfg.length_y_m)) {
        throw InvalidArgument("moving_point: sample " + std::to_string(k) + ", (" +
                              format_number(x) + ", " + format_number(y) +
                              ") m, is off the plate");
      }
    }
  }
  const PlatePoint hood = sc.disturbance_at.value_or(cfg.disturbance);
  const PlatePoint poi = sc.poi_at.value_or(cfg.poi);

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
  Bin.col(nu) = stage.mode_shapes_at(hood);
  Matrix Cout(ny + 1, nm);
  for (Index j = 0; j < ny; ++j) Cout.row(j) = stage.mode_shapes_at(cfg.sensors[j]).transpose();
  Cout.row(ny) = stage.mode_shapes_at(poi).transpose();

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
  for (Matrix* m : {&rec.u, &rec.y, &rec.z, &rec.d}) prefault(m->data(), m->size());
  rec.u_channels = make_channels("u", nu, "u");
  rec.y_channels = make_channels("y", ny, "y");
  rec.z_channels = make_channels("z", 1, "z");
  rec.d_channels = make_channels("d", 1, "d");

  // Boost.Random's normal distribution (the ziggurat method) on the 64-bit Mersenne twister:
  // about half the cost of std::normal_distribution's polar method, which rejects a fifth of
  // its draws.
  std::mt19937_64 gen(sc.seed);
  boost::random::normal_distribution<double> normal(0.0, 1.0);
  const double rw_step = std::sqrt(sc.disturbance.random_walk_intensity * ts);
  double random_walk = 0.0;

  // The loop. Everything between the modal state and the next modal forces is linear, so the
  // products are regrouped to keep the sample-to-sample dependence short:
  //   one pass over the modes gives the sensors y = Cy q, the POI z = cz q and the DOF errors
  //   W q with W = S Cy (e_dof = S e = −W q − S n): the rows [Cy; cz; W] padded to kW lanes,
  //   the columns over kAcc independent partial sums;
  //   u_dof,j = C_j x_j + D_j e_dof,j per DOF, x_j ← A_j x_j + B_j e_dof,j (A, B as kW-lane
  //   columns), u = A_dec u_dof;
  //   the modal forces f = G u_dof + h with G = Bu A_dec (n_modes × 3) and h = Bu (excitation on
  //   u + actuator noise) + bd d, the parts that do not depend on the state;
  //   the exact ZOH step of every mode on f.
  // With the computational delay the forces take the previous sample's u_dof. Vectors over the
  // modes are padded to kW and aligned, so the compiler keeps them in SIMD registers.
  constexpr Index kW = 8, kAcc = 4;
  const Index nmp = (nm + kW - 1) / kW * kW;  // padded number of modes
  const Index no = ny + 1 + 3;                // rows of the mode pass: y, z, W q
  const Index ob = (no + kW - 1) / kW, ldc = ob * kW;  // kW-row blocks of those rows
  using AVec = Eigen::Matrix<double, Eigen::Dynamic, 1>;  // aligned to the packet size
  const Matrix Wq = S * Cout.topRows(ny);                // 3 × nm
  AVec cext = AVec::Zero(nm * ldc);                      // column i: [Cy; cz; W](:, i), padded
  for (Index i = 0; i < nm; ++i) {
    for (Index j = 0; j <= ny; ++j) cext(i * ldc + j) = Cout(j, i);
    for (Index j = 0; j < 3; ++j) cext(i * ldc + ny + 1 + j) = Wq(j, i);
  }
  std::vector<double> out(static_cast<std::size_t>(ldc));
  const Matrix Gm = Bin.leftCols(nu) * Adec;  // nm × 3
  AVec G = AVec::Zero(3 * nmp), Bu = AVec::Zero(nu * nmp), bd = AVec::Zero(nmp);
  for (Index j = 0; j < 3; ++j) G.segment(j * nmp, nm) = Gm.col(j);
  for (Index j = 0; j < nu; ++j) Bu.segment(j * nmp, nm) = Bin.col(j);
  bd.head(nm) = Bin.col(nu);
  AVec A11 = AVec::Zero(nmp), A12 = AVec::Zero(nmp), A21 = AVec::Zero(nmp),
       A22 = AVec::Zero(nmp), G1 = AVec::Zero(nmp), G2 = AVec::Zero(nmp);
  A11.head(nm) = a11;
  A12.head(nm) = a12;
  A21.head(nm) = a21;
  A22.head(nm) = a22;
  G1.head(nm) = g1;
  G2.head(nm) = g2;
  // Each DOF controller with its state padded to w lanes (a multiple of kW). When a lane is
  // free (n < w), lane n carries C x: the update computes C x(k+1) = (C A) x(k) + (C B) e(k)
  // along with the state, so u_dof = x_n + D e needs no dot product after the DOF error.
  struct FlatCtl {
    Index n = 0, w = 0;    // states, padded lanes
    bool cx_lane = false;  // lane n holds C x
    AVec A, B, C, x, xn;   // A column-major w × n, B (w), C (n), x and x⁺ (w; padding zero)
    double D = 0.0;
  };
  std::vector<FlatCtl> fc(3);
  for (Index j = 0; j < 3; ++j) {
    FlatCtl& c = fc[j];
    c.n = ctl[j].A.rows();
    c.w = std::max<Index>(kW, (c.n + kW - 1) / kW * kW);
    c.cx_lane = c.n < c.w;
    c.A = AVec::Zero(c.w * c.n);
    c.B = AVec::Zero(c.w);
    for (Index i = 0; i < c.n; ++i) {
      for (Index r = 0; r < c.n; ++r) c.A(i * c.w + r) = ctl[j].A(r, i);
      c.B(i) = ctl[j].B(i, 0);
    }
    if (c.cx_lane) {
      const Matrix CA = ctl[j].C * ctl[j].A, CB = ctl[j].C * ctl[j].B;
      for (Index i = 0; i < c.n; ++i) c.A(i * c.w + c.n) = CA(0, i);
      c.B(c.n) = CB(0, 0);
    }
    c.C = ctl[j].C.row(0).transpose();
    c.x = AVec::Zero(c.w);
    c.xn = AVec::Zero(c.w);
    c.D = ctl[j].D;
  }
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> S_rm = S;
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> A_rm = Adec;
  const bool delay = cfg.computational_delay;
  const bool u_extra = (excited && sc.excited_input < nu) || sc.actuator_noise_n > 0.0;
  double* yk = rec.y.data();
  double* uk = rec.u.data();
  double* zr = rec.z.data();
  double* dr = rec.d.data();
  const double* exc = excited ? sc.excitation.data() : nullptr;
  double udof[3] = {0.0, 0.0, 0.0}, udof_prev[3] = {0.0, 0.0, 0.0};
  std::vector<double> uprev(nu, 0.0), noise(ny, 0.0), unoise(nu, 0.0), uexc(nu, 0.0);
  // The loop for kRows padded modes: fixed-size arrays (straight-line SIMD code) for the
  // common sizes, dynamic beyond.
  auto run = [&]<int kRows>() {
  using Arr = Eigen::Array<double, kRows, 1>;
  const Arr a11v = A11.array(), a12v = A12.array(), a21v = A21.array(), a22v = A22.array(),
            g1v = G1.array(), g2v = G2.array();
  // The hood's modal input; with a moving point it is the mode shapes at ρ(k), which z uses
  // as well.
  Arr bdv = bd.array();
  const Arr gc0 = G.segment(0, nmp).array(), gc1 = G.segment(nmp, nmp).array(),
            gc2 = G.segment(2 * nmp, nmp).array();
  Arr Q = Arr::Zero(nmp), Qn = Arr::Zero(nmp), V = Arr::Zero(nmp), F = Arr::Zero(nmp),
      H = Arr::Zero(nmp);
  for (Index k = 0; k < N; ++k) {
    const double t = static_cast<double>(k) * ts;
    // The noise, in the order of the draws: sensors, POI sensor, random walk, actuators.
    for (Index j = 0; j < ny; ++j)
      noise[j] = sc.sensor_noise_m > 0.0 ? sc.sensor_noise_m * normal(gen) : 0.0;
    const double znoise = sc.z_sensor_noise_m > 0.0 ? sc.z_sensor_noise_m * normal(gen) : 0.0;
    double dk = sc.disturbance.constant_n + random_walk;
    for (const Sinusoid& sn : sc.disturbance.sines)
      dk += sn.amplitude_n * std::sin(2.0 * M_PI * sn.freq_hz * t + sn.phase_rad);
    for (Index j = 0; j < nu; ++j) uexc[j] = 0.0;
    if (excited) {
      if (sc.excited_input < nu)
        uexc[sc.excited_input] = exc[k];
      else
        dk += exc[k];
    }
    dr[k] = dk;
    if (moving) {
      stage.mode_shapes_at({sc.moving_point(k, 0), sc.moving_point(k, 1)},
                           std::span<double>(bdv.data(), static_cast<std::size_t>(nm)));
    }
    if (rw_step > 0.0) random_walk += rw_step * normal(gen);
    if (sc.actuator_noise_n > 0.0)
      for (Index j = 0; j < nu; ++j) unoise[j] = sc.actuator_noise_n * normal(gen);
    // The forces' part that does not depend on the state: h = Bu (u_exc + noise) + bd d.
    H = bdv * dk;
    if (u_extra)
      for (Index j = 0; j < nu; ++j)
        H += Bu.segment(j * nmp, nmp).array() * (uexc[j] + unoise[j]);
    // S n, the sensor noise in the DOF errors.
    double sn[3];
    for (Index j = 0; j < 3; ++j) {
      double acc = 0.0;
      for (Index i = 0; i < ny; ++i) acc += S_rm(j, i) * noise[i];
      sn[j] = acc;
    }

    // One pass over the modes: out = [Cy; cz; W] q.
    for (Index b = 0; b < ob; ++b) {
      double acc[kAcc][kW] = {};
      const double* cb = cext.data() + b * kW;
      Index i = 0;
      for (; i + kAcc <= nm; i += kAcc)
        for (Index a = 0; a < kAcc; ++a) {
          const double* c = cb + (i + a) * ldc;
          const double qi = Q(i + a);
          for (Index l = 0; l < kW; ++l) acc[a][l] += c[l] * qi;
        }
      for (Index a = 0; i < nm; ++i, ++a) {
        const double* c = cb + i * ldc;
        const double qi = Q(i);
        for (Index l = 0; l < kW; ++l) acc[a][l] += c[l] * qi;
      }
      for (Index l = 0; l < kW; ++l)
        out[b * kW + l] = (acc[0][l] + acc[1][l]) + (acc[2][l] + acc[3][l]);
    }
    for (Index j = 0; j < ny; ++j) yk[k + j * N] = out[j] + noise[j];
    zr[k] = (moving ? (bdv.head(nm) * Q.head(nm)).sum() : out[ny]) + znoise;

    // The controllers, each state update in kW-lane blocks held in registers.
    for (Index j = 0; j < 3; ++j) {
      FlatCtl& c = fc[j];
      const double edof = -(out[ny + 1 + j] + sn[j]);
      double cx = 0.0;
      if (c.cx_lane) {
        cx = c.x(c.n);
      } else {
        for (Index i = 0; i < c.n; ++i) cx += c.C(i) * c.x(i);
      }
      udof[j] = cx + c.D * edof;
      for (Index b = 0; b < c.w; b += kW) {
        double acc[kW];
        const double* bb = c.B.data() + b;
        for (Index l = 0; l < kW; ++l) acc[l] = bb[l] * edof;
        for (Index i = 0; i < c.n; ++i) {
          const double* a = c.A.data() + i * c.w + b;
          const double xi = c.x(i);
          for (Index l = 0; l < kW; ++l) acc[l] += a[l] * xi;
        }
        for (Index l = 0; l < kW; ++l) c.xn(b + l) = acc[l];
      }
      c.x.swap(c.xn);
    }
    // u = A_dec u_dof (applied now, or one sample late).
    const double* ud = delay ? udof_prev : udof;
    for (Index j = 0; j < nu; ++j) {
      const double uc = A_rm(j, 0) * udof[0] + A_rm(j, 1) * udof[1] + A_rm(j, 2) * udof[2];
      uk[k + j * N] = (delay ? uprev[j] : uc) + uexc[j];
      uprev[j] = uc;
    }
    // f = G u_dof + h, then the exact ZOH step of every mode (Eigen's packets over the
    // padded modes).
    F = gc0 * ud[0] + gc1 * ud[1] + gc2 * ud[2] + H;
    Qn = a11v * Q + a12v * V + g1v * F;
    V = a21v * Q + a22v * V + g2v * F;
    Q.swap(Qn);
    for (Index j = 0; j < 3; ++j) udof_prev[j] = udof[j];
  }
  };
  switch (nmp / kW) {
    case 1: run.template operator()<kW>(); break;
    case 2: run.template operator()<2 * kW>(); break;
    case 3: run.template operator()<3 * kW>(); break;
    case 4: run.template operator()<4 * kW>(); break;
    case 5: run.template operator()<5 * kW>(); break;
    case 6: run.template operator()<6 * kW>(); break;
    default: run.template operator()<Eigen::Dynamic>(); break;
  }
  return rec;
}

}  // namespace poise
