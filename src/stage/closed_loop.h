// The stage's closed loop as a prepared object that advances one sample per step (internal to
// the stage layer; simulate_closed_loop in simulate.cc drives it).
//
// Everything between the modal state and the next modal forces is linear, so the products are
// regrouped to keep the sample-to-sample dependence short:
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
#pragma once

#include <Eigen/Core>
#include <span>
#include <vector>

#include "poise/core/types.h"
#include "poise/stage/stage.h"

namespace poise::stage_internal {

constexpr Index kW = 8;    // lanes of a padded block
constexpr Index kAcc = 4;  // independent partial sums of the mode pass

using AVec = Eigen::Matrix<double, Eigen::Dynamic, 1>;  // aligned to the packet size
using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// One DOF controller with its state padded to w lanes (a multiple of kW). When a lane is free
// (n < w), lane n carries C x: the update computes C x(k+1) = (C A) x(k) + (C B) e(k) along
// with the state, so u_dof = x_n + D e needs no dot product after the DOF error.
struct FlatController {
  Index n = 0, w = 0;    // states, padded lanes
  bool cx_lane = false;  // lane n holds C x
  AVec A, B, C;          // A column-major w × n, B (w), C (n)
  double D = 0.0;
};

// The loop's coefficients, prepared once from the stage, the hood's and the POI's positions.
struct LoopCoefficients {
  Index nm = 0, nmp = 0;  // modes, padded to kW
  Index nu = 0, ny = 0;   // actuators, sensors
  Index ob = 0, ldc = 0;  // kW-row blocks of the mode pass's rows [Cy; cz; W], padded rows
  AVec cext;              // column i: [Cy; cz; W](:, i), padded to ldc
  AVec G, Bu, bd;         // G = Bu A_dec (3 columns of nmp), Bu (nu columns), the hood's bd
  AVec A11, A12, A21, A22, G1, G2;          // the modes' ZOH blocks Φ and Γ
  std::vector<FlatController> controllers;  // the three DOFs
  RowMajor S, Adec;                         // sensors → DOF errors, DOF forces → actuators
  bool delay = false;                       // the computational delay of one sample
};

LoopCoefficients prepare_loop(const Stage& stage, const PlatePoint& hood, const PlatePoint& poi);

// One sample's inputs that do not depend on the state.
struct SampleInput {
  double d = 0.0;                   // the hood force d(k)
  const double* u_exc = nullptr;    // nu: the excitation added to u(k) (null: none)
  const double* u_noise = nullptr;  // nu: actuator force noise (null: none)
  const double* noise = nullptr;    // ny: the sensor noise n(k)
  double z_noise = 0.0;             // the POI sensor's noise
};

// One sample's outputs, written where the caller points (entry j at [j · stride]).
struct SampleOutput {
  double* y = nullptr;  // ny: the sensors y(k)
  double* u = nullptr;  // nu: the actuator forces u(k) as applied over [t_k, t_k+1)
  Index stride = 1;     // between the entries of y and of u
  double z = 0.0;       // the POI z(k)
};

// The closed loop for kRows padded modes: fixed-size arrays (straight-line SIMD code) for the
// common sizes, Eigen::Dynamic beyond.
template <int kRows>
class ClosedLoop {
 public:
  using Arr = Eigen::Array<double, kRows, 1>;

  // At rest: the modal state, the controllers' states and the delayed forces are zero.
  ClosedLoop(const LoopCoefficients& c, bool moving)
      : c_(c),
        moving_(moving),
        a11_(c.A11.array()),
        a12_(c.A12.array()),
        a21_(c.A21.array()),
        a22_(c.A22.array()),
        g1_(c.G1.array()),
        g2_(c.G2.array()),
        bd_(c.bd.array()),
        gc0_(c.G.segment(0, c.nmp).array()),
        gc1_(c.G.segment(c.nmp, c.nmp).array()),
        gc2_(c.G.segment(2 * c.nmp, c.nmp).array()),
        q_(Arr::Zero(c.nmp)),
        v_(Arr::Zero(c.nmp)),
        qn_(Arr::Zero(c.nmp)),
        f_(Arr::Zero(c.nmp)),
        h_(Arr::Zero(c.nmp)),
        out_(static_cast<std::size_t>(c.ldc)),
        uprev_(static_cast<std::size_t>(c.nu), 0.0),
        zeros_(static_cast<std::size_t>(c.nu), 0.0) {
    for (const FlatController& fc : c.controllers) {
      x_.push_back(AVec::Zero(fc.w));
      xn_.push_back(AVec::Zero(fc.w));
    }
  }

  // The hood's modal input bd (nm entries): a moving point overwrites it before each step with
  // the mode shapes at ρ(k), which z then uses as well.
  std::span<double> hood_shapes() {
    return std::span<double>(bd_.data(), static_cast<std::size_t>(c_.nm));
  }

  // Sample k: the outputs at t_k from the state, then the state to t_{k+1}.
  EIGEN_ALWAYS_INLINE void step(const SampleInput& in, SampleOutput& o) {
    const Index nu = c_.nu, ny = c_.ny, nm = c_.nm, nmp = c_.nmp;
    // An absent input reads zeros, so no load below depends on a null test: GCC vectorizes
    // `p ? p[j] : 0.0` over j as AVX-512 masked loads from p, and a masked load from a null
    // pointer, with every lane masked off, still takes the fault-suppression path: on this
    // stage's loop about 190 ns a sample on Zen 5, two thirds of the step (docs/benchmarks.md).
    const double* u_exc = in.u_exc ? in.u_exc : zeros_.data();
    const double* u_noise = in.u_noise ? in.u_noise : zeros_.data();
    // Temporaries over the modes: locals (registers) for the fixed sizes, members for Dynamic
    // (no allocation in a step; a default-constructed dynamic array holds nothing).
    Arr h_local, f_local;
    Arr& h = kRows == Eigen::Dynamic ? h_ : h_local;
    Arr& f = kRows == Eigen::Dynamic ? f_ : f_local;
    // The forces' part that does not depend on the state: h = Bu (u_exc + noise) + bd d.
    h = bd_ * in.d;
    if (in.u_exc || in.u_noise)
      for (Index j = 0; j < nu; ++j)
        h += c_.Bu.segment(j * nmp, nmp).array() * (u_exc[j] + u_noise[j]);
    // S n, the sensor noise in the DOF errors.
    double sn[3];
    for (Index j = 0; j < 3; ++j) {
      double acc = 0.0;
      for (Index i = 0; i < ny; ++i) acc += c_.S(j, i) * in.noise[i];
      sn[j] = acc;
    }
    mode_pass();
    for (Index j = 0; j < ny; ++j) o.y[j * o.stride] = out_[j] + in.noise[j];
    o.z = (moving_ ? (bd_.head(nm) * q_.head(nm)).sum() : out_[ny]) + in.z_noise;
    double udof[3];
    for (Index j = 0; j < 3; ++j) udof[j] = control(j, -(out_[ny + 1 + j] + sn[j]));
    // u = A_dec u_dof (applied now, or one sample late).
    const double* ud = c_.delay ? udof_prev_ : udof;
    for (Index j = 0; j < nu; ++j) {
      const double uc = c_.Adec(j, 0) * udof[0] + c_.Adec(j, 1) * udof[1] + c_.Adec(j, 2) * udof[2];
      o.u[j * o.stride] = (c_.delay ? uprev_[j] : uc) + u_exc[j];
      uprev_[j] = uc;
    }
    // f = G u_dof + h, then the exact ZOH step of every mode (Eigen's packets over the padded
    // modes).
    f = gc0_ * ud[0] + gc1_ * ud[1] + gc2_ * ud[2] + h;
    if constexpr (kRows == Eigen::Dynamic) {
      qn_ = a11_ * q_ + a12_ * v_ + g1_ * f;
      v_ = a21_ * q_ + a22_ * v_ + g2_ * f;
      q_.swap(qn_);  // swaps the storage
    } else {
      const Arr q = q_, v = v_;  // in registers
      q_ = a11_ * q + a12_ * v + g1_ * f;
      v_ = a21_ * q + a22_ * v + g2_ * f;
    }
    for (Index j = 0; j < 3; ++j) udof_prev_[j] = udof[j];
  }

 private:
  // out = [Cy; cz; W] q, one pass over the modes.
  EIGEN_ALWAYS_INLINE void mode_pass() {
    const Index nm = c_.nm, ldc = c_.ldc;
    for (Index b = 0; b < c_.ob; ++b) {
      double acc[kAcc][kW] = {};
      const double* cb = c_.cext.data() + b * kW;
      Index i = 0;
      for (; i + kAcc <= nm; i += kAcc)
        for (Index a = 0; a < kAcc; ++a) {
          const double* col = cb + (i + a) * ldc;
          const double qi = q_(i + a);
          for (Index l = 0; l < kW; ++l) acc[a][l] += col[l] * qi;
        }
      for (Index a = 0; i < nm; ++i, ++a) {
        const double* col = cb + i * ldc;
        const double qi = q_(i);
        for (Index l = 0; l < kW; ++l) acc[a][l] += col[l] * qi;
      }
      for (Index l = 0; l < kW; ++l)
        out_[b * kW + l] = (acc[0][l] + acc[1][l]) + (acc[2][l] + acc[3][l]);
    }
  }

  // DOF j's controller on its error: returns u_dof,j and advances its state, in kW-lane blocks
  // held in registers.
  EIGEN_ALWAYS_INLINE double control(Index j, double edof) {
    const FlatController& fc = c_.controllers[j];
    AVec& x = x_[j];
    AVec& xn = xn_[j];
    double cx = 0.0;
    if (fc.cx_lane) {
      cx = x(fc.n);
    } else {
      for (Index i = 0; i < fc.n; ++i) cx += fc.C(i) * x(i);
    }
    const double u = cx + fc.D * edof;
    for (Index b = 0; b < fc.w; b += kW) {
      double acc[kW];
      const double* bb = fc.B.data() + b;
      for (Index l = 0; l < kW; ++l) acc[l] = bb[l] * edof;
      for (Index i = 0; i < fc.n; ++i) {
        const double* a = fc.A.data() + i * fc.w + b;
        const double xi = x(i);
        for (Index l = 0; l < kW; ++l) acc[l] += a[l] * xi;
      }
      for (Index l = 0; l < kW; ++l) xn(b + l) = acc[l];
    }
    x.swap(xn);
    return u;
  }

  const LoopCoefficients& c_;
  bool moving_;
  const Arr a11_, a12_, a21_, a22_, g1_, g2_;
  Arr bd_;
  const Arr gc0_, gc1_, gc2_;
  Arr q_, v_;       // modal displacements and velocities
  Arr qn_, f_, h_;  // Dynamic only: the next q, the forces, their state-independent part
  std::vector<double> out_;
  std::vector<AVec> x_, xn_;  // the controllers' states and their next values
  double udof_prev_[3] = {0.0, 0.0, 0.0};
  std::vector<double> uprev_;
  std::vector<double> zeros_;  // nu zeros: an absent excitation or actuator noise
};

}  // namespace poise::stage_internal
