// Test helper (header-only, used by the ident tests): a small sampled closed loop independent
// of the stage simulator. Plant: inputs [u1, u2, d], outputs [y1, y2, z]; heave and pitch rigid
// modes and one flexible mode at 80 Hz (ζ = 0.02), ZOH-discretized; decentralized discrete PD
// control u_i = −kp y_i − kd (y_i(k) − y_i(k−1))/Ts plus the excitation.
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "poise/core/discretize.h"
#include "poise/core/standard_plant.h"
#include "poise/core/time_record.h"
#include "poise/ident/multisine.h"

namespace poise::testing_loop {

inline constexpr double kFs = 2000.0;
inline constexpr double kModeHz = 80.0;
inline constexpr double kModeZeta = 0.02;

// Modal standard plant: Σ c_i b_iᵀ / (s² + 2ζωs + ω²) over heave, pitch (ω = 0) and the mode.
inline StandardPlant test_plant(double mode_hz = kModeHz, double zeta = kModeZeta) {
  const double w = 2.0 * M_PI * mode_hz;
  Matrix b(3, 3), c(3, 3);  // columns: modes; rows: [u1 u2 d] and [y1 y2 z]
  b << 1.0, -1.0, 0.6,      //
      1.0, 1.0, 0.6,        //
      1.0, 0.2, -1.2;
  c << 1.0, -1.0, 0.5,  //
      1.0, 1.0, 0.5,    //
      1.0, 0.3, -1.0;
  Matrix A = Matrix::Zero(6, 6), B = Matrix::Zero(6, 3), C = Matrix::Zero(3, 6);
  const double om[3] = {0.0, 0.0, w};
  const double ze[3] = {0.0, 0.0, zeta};
  for (int i = 0; i < 3; ++i) {
    A(2 * i, 2 * i + 1) = 1.0;
    A(2 * i + 1, 2 * i) = -om[i] * om[i];
    A(2 * i + 1, 2 * i + 1) = -2.0 * ze[i] * om[i];
    B.row(2 * i + 1) = b.col(i).transpose();
    C.col(2 * i) = c.col(i);
  }
  return StandardPlant::from_blocks(A, B.leftCols(2), B.rightCols(1), C.topRows(2), C.bottomRows(1),
                                    Matrix::Zero(2, 2), Matrix::Zero(2, 1), Matrix::Zero(1, 2),
                                    Matrix::Zero(1, 1));
}

struct LoopParams {
  double noise_y = 1e-9;
  double noise_z = 1e-9;
  double kp = 2.0 * std::pow(2.0 * M_PI * 10.0, 2) / 2.0;  // 10 Hz on the 2·(1/s²) loops
  double kd = 2.0 * 0.7 * 2.0 * M_PI * 10.0 / 2.0;
  Index periods = 10;  // total periods simulated (transient included)
};

// One experiment: excitation @p exc (N×1) at input @p excited of [u1 u2 d].
inline TimeRecord simulate_loop(const StandardPlant& plant, const Vector& exc, Index excited,
                                Index period, const LoopParams& lp, std::uint64_t seed) {
  const StateSpace sd = c2d(plant.system(), 1.0 / kFs);
  const Index N = exc.size(), nx = sd.num_states();
  std::mt19937_64 gen(seed);
  std::normal_distribution<double> nd;
  TimeRecord rec;
  rec.fs_hz = kFs;
  rec.period = period;
  rec.excited = excited;
  rec.r = exc;
  rec.u.resize(N, 2);
  rec.y.resize(N, 2);
  rec.z.resize(N, 1);
  rec.d.resize(N, 1);
  Vector x = Vector::Zero(nx);
  Vector yprev = Vector::Zero(2);
  for (Index k = 0; k < N; ++k) {
    const Vector out = sd.C() * x;
    Vector y = out.head(2);
    y(0) += lp.noise_y * nd(gen);
    y(1) += lp.noise_y * nd(gen);
    const double z = out(2) + lp.noise_z * nd(gen);
    Vector u = -lp.kp * y - lp.kd * kFs * (y - yprev);
    yprev = y;
    double d = 0.0;
    if (excited < 2)
      u(excited) += exc(k);
    else
      d = exc(k);
    Vector w(3);
    w << u, d;
    rec.u.row(k) = u.transpose();
    rec.y.row(k) = y.transpose();
    rec.z(k, 0) = z;
    rec.d(k, 0) = d;
    x = sd.A() * x + sd.B() * w;
  }
  return rec;
}

inline std::vector<TimeRecord> run_loop_experiments(const StandardPlant& plant, const Multisine& ms,
                                                    const LoopParams& lp) {
  std::vector<TimeRecord> out;
  for (Index e = 0; e < 3; ++e)
    out.push_back(simulate_loop(plant, ms.repeat(lp.periods).col(0), e, ms.period, lp,
                                1000 + static_cast<std::uint64_t>(e)));
  return out;
}

}  // namespace poise::testing_loop
