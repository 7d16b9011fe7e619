// The badly scaled problems this project solves: the filter Riccati equation of an augmented
// flexible-plate observer in SI units (rigid heave + one flexible mode + an integrator
// disturbance state), swept over the sensor noise intensity r from 1e-12 to 1e-24 m²·s, and its
// discrete twin (ZOH at 10 kHz, sensor noise σ from 100 nm down to 0.1 nm, R = σ²).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <unsupported/Eigen/MatrixFunctions>

#include "poise/linalg/gains.h"
#include "poise/linalg/riccati.h"
#include "test_util.h"

namespace poise {
namespace {

// Plate: mass 12 kg (heave), first flexible mode 120 Hz, ζ = 1 %, modal mass 3 kg; one actuator
// (mode shape 1.0), the disturbance at the exposure point (mode shape 1.5), two sensors (mode
// shapes 0.8 and −0.6). States x = [z ż q q̇ d]: d is the integrator (random walk) disturbance.
struct PlateObserverModel {
  Matrix A, Bu, Bd, C;
  PlateObserverModel() {
    const double m = 12.0, mm = 3.0, w = 2 * M_PI * 120.0, zeta = 0.01;
    A = Matrix::Zero(5, 5);
    A(0, 1) = 1.0;
    A(1, 4) = 1.0 / m;
    A(2, 3) = 1.0;
    A(3, 2) = -w * w;
    A(3, 3) = -2 * zeta * w;
    A(3, 4) = 1.5 / mm;
    Bu = Matrix::Zero(5, 1);
    Bu(1, 0) = 1.0 / m;
    Bu(3, 0) = 1.0 / mm;
    Bd = Matrix::Zero(5, 1);
    Bd(4, 0) = 1.0;
    C = Matrix::Zero(2, 5);
    C << 1, 0, 0.8, 0, 0, 1, 0, -0.6, 0, 0;
  }
  // Qn = Bd q Bd' + Bu qs Bu': disturbance random walk q = 1e2 N²/s, actuator noise
  // qs = 1e-2 N²·s (without it the rigid body is not reachable from the noise: not stabilizable).
  Matrix Qn() const { return Bd * 1e2 * Bd.transpose() + Bu * 1e-2 * Bu.transpose(); }
};

TEST(ObserverSweep, ContinuousFilterRiccatiFrom1e12To1e24) {
  const PlateObserverModel p;
  const Matrix Qn = p.Qn();
  for (int k = 12; k <= 24; ++k) {
    const double r = std::pow(10.0, -k);
    const Matrix R = r * Matrix::Identity(2, 2);
    // Filter Riccati A P + P Aᵀ − P Cᵀ R⁻¹ C P + Qn = 0 as the CARE of (Aᵀ, Cᵀ, Qn, R).
    const RiccatiResult res = solve_care(p.A.transpose(), p.C.transpose(), Qn, R);
    ASSERT_TRUE(res.ok()) << "r = 1e-" << k << ": " << to_string(res.status) << ": " << res.message;
    const double resid = test::care_residual(p.A.transpose(), p.C.transpose(), Qn, R, res.X);
    const Matrix L = res.K.transpose();
    const double pole = test::max_real(test::eig(p.A - L * p.C));
    std::printf("CARE r=1e-%d  residual %.1e  rcond %.1e  slowest pole %.3g rad/s\n", k, resid,
                res.rcond, pole);
    EXPECT_LT(resid, 1e-13) << "r = 1e-" << k;
    EXPECT_LT(pole, 0.0) << "r = 1e-" << k;
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Matrix>(res.X).eigenvalues().minCoeff(),
              -1e-12 * res.X.norm());
    // lqe gives the same gain.
    const GainResult g = lqe(p.A, Matrix::Identity(5, 5), p.C, Qn, R);
    EXPECT_LT((g.K - L).norm(), 1e-10 * L.norm());
  }
}

TEST(ObserverSweep, DiscreteFilterRiccatiAt10kHz) {
  const PlateObserverModel p;
  const Matrix Qn = p.Qn();
  const double Ts = 1e-4;
  // Van Loan: expm([−A Qn; 0 Aᵀ] Ts) = [· F12; 0 F22], Ad = F22ᵀ, Qd = Ad F12.
  Matrix M = Matrix::Zero(10, 10);
  M.topLeftCorner(5, 5) = -p.A;
  M.topRightCorner(5, 5) = Qn;
  M.bottomRightCorner(5, 5) = p.A.transpose();
  const Matrix F = (M * Ts).exp();
  const Matrix Ad = F.bottomRightCorner(5, 5).transpose();
  Matrix Qd = Ad * F.topRightCorner(5, 5);
  Qd = 0.5 * (Qd + Qd.transpose()).eval();
  EXPECT_LT((Ad - (p.A * Ts).exp()).norm(), 1e-13 * Ad.norm());
  for (double sigma : {1e-7, 3e-8, 1e-8, 3e-9, 1e-9, 3e-10, 1e-10}) {
    const Matrix R = sigma * sigma * Matrix::Identity(2, 2);
    const RiccatiResult res = solve_dare(Ad.transpose(), p.C.transpose(), Qd, R);
    ASSERT_TRUE(res.ok()) << "sigma = " << sigma << ": " << to_string(res.status) << ": "
                          << res.message;
    const double resid = test::dare_residual(Ad.transpose(), p.C.transpose(), Qd, R, res.X);
    const Matrix L = res.K.transpose();
    const double rho = test::max_abs(test::eig(Ad - L * p.C));
    std::printf("DARE sigma=%.0e m  residual %.1e  rcond %.1e  spectral radius 1-%.3g\n", sigma,
                resid, res.rcond, 1 - rho);
    EXPECT_LT(resid, 1e-13) << "sigma = " << sigma;
    EXPECT_LT(rho, 1.0) << "sigma = " << sigma;
    // dlqe: current-estimator gain M with L = Ad M.
    const DiscreteKalmanResult k = dlqe(Ad, Matrix::Identity(5, 5), p.C, Qd, R);
    EXPECT_LT((k.L - L).norm(), 1e-10 * L.norm());
    EXPECT_LT((k.L - Ad * k.M).norm(), 1e-10 * k.L.norm());
  }
}

TEST(ObserverSweep, UnexcitedRigidBodyHasNoStabilizingSolution) {
  // If no noise reaches the rigid body (here: d decoupled from it and no actuator noise), the
  // rigid double integrator is an undamped mode the filter cannot move: the Hamiltonian pencil
  // has eigenvalues at 0 and there is no stabilizing solution (the reason for the actuator
  // noise term of Qn, docs/method.md §4). The solver reports it and returns no X.
  const PlateObserverModel p;
  Matrix A = p.A;
  A(1, 4) = 0.0;  // d does not act on the rigid body
  const Matrix Qn = p.Bd * 1e2 * p.Bd.transpose();
  const RiccatiResult res =
      solve_care(A.transpose(), p.C.transpose(), Qn, 1e-22 * Matrix::Identity(2, 2));
  EXPECT_FALSE(res.ok());
  EXPECT_EQ(res.status, RiccatiStatus::kEigenvaluesOnBoundary) << res.message;
  EXPECT_EQ(res.X.size(), 0);
}

}  // namespace
}  // namespace poise
