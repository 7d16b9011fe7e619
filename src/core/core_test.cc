#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <sstream>

#include "poise/core/analysis.h"
#include "poise/core/discretize.h"
#include "poise/core/error.h"
#include "poise/core/frf.h"
#include "poise/core/interconnect.h"
#include "poise/core/simulate.h"
#include "poise/core/standard_plant.h"
#include "poise/core/time_record.h"

namespace poise {
namespace {

Matrix randn(Index r, Index c, std::mt19937& gen) {
  std::normal_distribution<double> nd;
  Matrix m(r, c);
  for (Index j = 0; j < c; ++j)
    for (Index i = 0; i < r; ++i) m(i, j) = nd(gen);
  return m;
}

StateSpace random_stable(Index n, Index m, Index p, unsigned seed, double ts = 0.0) {
  std::mt19937 gen(seed);
  Matrix A = randn(n, n, gen);
  if (ts > 0.0) {
    A *= 0.9 / A.operatorNorm();
  } else {
    A -= (A.operatorNorm() + 0.5) * Matrix::Identity(n, n);
  }
  return StateSpace(A, randn(n, m, gen), randn(p, n, gen), randn(p, m, gen), ts);
}

CMatrix dense_response(const StateSpace& s, double f_hz) {
  const double w = 2 * M_PI * f_hz;
  const Complex z = s.is_discrete() ? std::exp(Complex(0, w * s.ts())) : Complex(0, w);
  const Index n = s.num_states();
  const CMatrix M = z * CMatrix::Identity(n, n) - s.A().cast<Complex>();
  return s.C().cast<Complex>() * M.fullPivLu().solve(s.B().cast<Complex>()) + s.D().cast<Complex>();
}

double max_rel_diff(const FrfData& a, const FrfData& b) {
  double worst = 0;
  for (Index k = 0; k < a.num_frequencies(); ++k)
    worst = std::max(worst, (a.at(k) - b.at(k)).norm() / std::max(1e-300, b.at(k).norm()));
  return worst;
}

TEST(StateSpace, RejectsBadShapesNamingTheMatrix) {
  try {
    StateSpace(Matrix::Zero(3, 3), Matrix::Zero(2, 1), Matrix::Zero(1, 3), Matrix::Zero(1, 1));
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("B: expected 3×any, got 2×1"), std::string::npos)
        << e.what();
  }
  Matrix A = Matrix::Zero(2, 2);
  A(0, 1) = std::nan("");
  EXPECT_THROW(StateSpace(A, Matrix::Zero(2, 1), Matrix::Zero(1, 2), Matrix::Zero(1, 1)),
               InvalidArgument);
  EXPECT_THROW(
      StateSpace(Matrix::Zero(2, 3), Matrix::Zero(2, 1), Matrix::Zero(1, 2), Matrix::Zero(1, 1)),
      InvalidArgument);
  EXPECT_THROW(StateSpace(Matrix::Zero(1, 1), Matrix::Zero(1, 1), Matrix::Zero(1, 1),
                          Matrix::Zero(1, 1), -1.0),
               InvalidArgument);
}

TEST(StateSpace, GroupsAndSubsystems) {
  const auto plant = StandardPlant::from_blocks(
      -Matrix::Identity(2, 2), Matrix::Ones(2, 3), Matrix::Constant(2, 1, 2.0), Matrix::Ones(4, 2),
      Matrix::Constant(1, 2, 3.0), Matrix::Zero(4, 3), Matrix::Zero(4, 1), Matrix::Zero(1, 3),
      Matrix::Constant(1, 1, 5.0));
  EXPECT_EQ(plant.nu(), 3);
  EXPECT_EQ(plant.nd(), 1);
  EXPECT_EQ(plant.ny(), 4);
  EXPECT_EQ(plant.nz(), 1);
  EXPECT_EQ(plant.Bd()(0, 0), 2.0);
  EXPECT_EQ(plant.Dzd()(0, 0), 5.0);
  const StateSpace dz = plant.system().select("d", "z");
  EXPECT_EQ(dz.num_inputs(), 1);
  EXPECT_EQ(dz.num_outputs(), 1);
  EXPECT_EQ(dz.D()(0, 0), 5.0);
  EXPECT_EQ(dz.inputs()[0].name, "d1");
  EXPECT_EQ(plant.system().output_index("z1"), 4);
  EXPECT_THROW(plant.system().input_index("nope"), InvalidArgument);
  // Groups out of order are refused.
  const StateSpace bad(Matrix::Zero(1, 1), Matrix::Zero(1, 2), Matrix::Zero(1, 1),
                       Matrix::Zero(1, 2), 0.0, {{"d", "d"}, {"u", "u"}}, {{"y", "y"}});
  EXPECT_THROW(StandardPlant{bad}, InvalidArgument);
}

TEST(FrequencyResponse, MatchesDenseSolveContinuousAndDiscrete) {
  for (double ts : {0.0, 1e-3}) {
    const auto sys = random_stable(30, 3, 4, 7, ts);
    const Vector f = logspace_hz(0.1, ts > 0 ? 400.0 : 1000.0, 50);
    const FrfData frf = frequency_response(sys, f);
    ASSERT_EQ(frf.num_outputs(), 4);
    ASSERT_EQ(frf.num_inputs(), 3);
    for (Index k = 0; k < f.size(); ++k) {
      const CMatrix ref = dense_response(sys, f(k));
      EXPECT_LT((frf.at(k) - ref).norm(), 1e-10 * ref.norm()) << "ts " << ts << " f " << f(k);
    }
  }
}

// A badly scaled realization: T A T⁻¹, T B, C T⁻¹ with T = diag(10^e), e from −4 to 4 (state
// units from 0.1 mm to 10 km in the same model), lightly damped. The exact response is that of
// the well-scaled realization, computed in long double. The Hessenberg solve must be as accurate
// as the dense LU of sI − A on the same badly scaled matrices (within a factor of 10), and the
// lanes of one batch (8 frequencies) must not influence each other: a frequency evaluated alone
// gives the same result.
TEST(FrequencyResponse, BadlyScaledSystemAsAccurateAsDenseSolve) {
  using CMatrixL = Eigen::Matrix<std::complex<long double>, Eigen::Dynamic, Eigen::Dynamic>;
  const Index n = 24, m = 3, p = 4;
  std::mt19937 gen(11);
  // Lightly damped modes (ζ = 0.002, 1 Hz to 2 kHz) in a random basis.
  Matrix A0 = Matrix::Zero(n, n);
  for (Index i = 0; i < n / 2; ++i) {
    const double w = 2 * M_PI * std::pow(10.0, 3.3 * i / (n / 2 - 1.0));
    A0(2 * i, 2 * i + 1) = w;
    A0(2 * i + 1, 2 * i) = -w;
    A0(2 * i + 1, 2 * i + 1) = -2 * 0.002 * w;
  }
  const Matrix V = randn(n, n, gen) + 4.0 * Matrix::Identity(n, n);
  const Matrix A = V * A0 * V.inverse();
  const Matrix B = randn(n, m, gen), C = randn(p, n, gen), D = randn(p, m, gen);
  Vector t(n);
  for (Index i = 0; i < n; ++i) t(i) = std::pow(10.0, -4.0 + 8.0 * i / (n - 1.0));
  const StateSpace scaled(t.asDiagonal() * A * t.cwiseInverse().asDiagonal(), t.asDiagonal() * B,
                          C * t.cwiseInverse().asDiagonal(), D);
  // Frequencies on and between the resonances.
  Vector f(61);
  for (Index k = 0; k < f.size(); ++k) f(k) = std::pow(10.0, 3.3 * k / (f.size() - 1.0)) * 1.0001;
  const FrfData frf = frequency_response(scaled, f);
  double worst_hess = 0, worst_dense = 0;
  for (Index k = 0; k < f.size(); ++k) {
    const std::complex<long double> s(0.0L, 2.0L * M_PI * f(k));
    const CMatrixL Ml = s * CMatrixL::Identity(n, n) - A.cast<std::complex<long double>>();
    const CMatrixL Gl = C.cast<std::complex<long double>>() *
                            Ml.fullPivLu().solve(B.cast<std::complex<long double>>()) +
                        D.cast<std::complex<long double>>();
    const CMatrix exact = Gl.cast<Complex>();
    const CMatrix Md =
        Complex(0.0, 2 * M_PI * f(k)) * CMatrix::Identity(n, n) - scaled.A().cast<Complex>();
    const CMatrix dense =
        scaled.C().cast<Complex>() * Md.partialPivLu().solve(scaled.B().cast<Complex>()) +
        D.cast<Complex>();
    worst_hess = std::max(worst_hess, (frf.at(k) - exact).norm() / exact.norm());
    worst_dense = std::max(worst_dense, (dense - exact).norm() / exact.norm());
  }
  const auto sci = [](double x) {
    std::ostringstream os;
    os << x;
    return os.str();
  };
  RecordProperty("hessenberg_rel_error", sci(worst_hess));
  RecordProperty("dense_rel_error", sci(worst_dense));
  EXPECT_LT(worst_hess, std::max(10.0 * worst_dense, 1e-13))
      << "Hessenberg " << worst_hess << ", dense LU " << worst_dense;
  for (Index k : {Index(0), Index(13), Index(60)}) {
    Vector one(1);
    one(0) = f(k);
    EXPECT_EQ((frequency_response(scaled, one).at(0) - frf.at(k)).norm(), 0.0) << "f " << f(k);
  }
}

TEST(FrequencyResponse, DoubleIntegratorIsMinusOneOverOmegaSquared) {
  Matrix A(2, 2);
  A << 0, 1, 0, 0;
  const StateSpace sys(A, Matrix(Eigen::Vector2d(0, 1)), Matrix(Eigen::RowVector2d(1, 0)),
                       Matrix::Zero(1, 1));
  Vector f(3);
  f << 1.0, 10.0, 100.0;
  const FrfData frf = frequency_response(sys, f);
  for (Index k = 0; k < 3; ++k) {
    const double w = 2 * M_PI * f(k);
    EXPECT_NEAR(frf.at(k)(0, 0).real(), -1.0 / (w * w), 1e-12 / (w * w));
    EXPECT_NEAR(frf.at(k)(0, 0).imag(), 0.0, 1e-12 / (w * w));
  }
}

TEST(Interconnect, FeedbackWithFeedthroughMatchesFrequencyDomain) {
  const auto g = random_stable(5, 2, 3, 1);
  auto k = random_stable(4, 3, 2, 2);
  k = StateSpace(k.A(), k.B(), 0.1 * k.C(), 0.1 * k.D());
  const Vector f = logspace_hz(0.1, 10.0, 7);
  for (double sign : {-1.0, 1.0}) {
    const auto cl = feedback(g, k, sign);
    const FrfData fc = frequency_response(cl, f);
    for (Index i = 0; i < f.size(); ++i) {
      const CMatrix G = dense_response(g, f(i)), K = dense_response(k, f(i));
      const CMatrix ref = (CMatrix::Identity(3, 3) - sign * G * K).fullPivLu().solve(G);
      EXPECT_LT((fc.at(i) - ref).norm(), 1e-9 * ref.norm());
    }
  }
  // Algebraic loop that is ill-posed: D_g D_k = I with positive feedback.
  const auto one = StateSpace::gain(Matrix::Identity(1, 1));
  EXPECT_THROW(feedback(one, one, 1.0), InvalidArgument);
}

TEST(Interconnect, SeriesParallelAppend) {
  const auto g1 = random_stable(3, 2, 2, 3), g2 = random_stable(4, 2, 2, 4);
  const Vector f = logspace_hz(0.5, 5.0, 5);
  const auto s = frequency_response(series(g1, g2), f);
  const auto p = frequency_response(parallel(g1, g2), f);
  const auto a = frequency_response(append(g1, g2), f);
  for (Index i = 0; i < f.size(); ++i) {
    const CMatrix G1 = dense_response(g1, f(i)), G2 = dense_response(g2, f(i));
    EXPECT_LT((s.at(i) - G2 * G1).norm(), 1e-10 * (G2 * G1).norm());
    EXPECT_LT((p.at(i) - (G1 + G2)).norm(), 1e-10 * (G1 + G2).norm());
    EXPECT_LT((a.at(i).topLeftCorner(2, 2) - G1).norm(), 1e-10 * G1.norm());
    EXPECT_LT((a.at(i).bottomRightCorner(2, 2) - G2).norm(), 1e-10 * G2.norm());
    EXPECT_EQ(a.at(i).topRightCorner(2, 2).norm(), 0.0);
  }
  EXPECT_THROW(series(g1, random_stable(2, 3, 1, 5)), InvalidArgument);
  EXPECT_THROW(parallel(g1, random_stable(2, 2, 2, 5, 0.1)), InvalidArgument);
}

TEST(Discretize, ZeroOrderHoldIsExactForFirstOrder) {
  const double a = -3.0, b = 2.0, T = 0.01;
  const StateSpace sys(Matrix::Constant(1, 1, a), Matrix::Constant(1, 1, b),
                       Matrix::Constant(1, 1, 1.0), Matrix::Zero(1, 1));
  const auto d = c2d(sys, T);
  EXPECT_NEAR(d.A()(0, 0), std::exp(a * T), 1e-15);
  EXPECT_NEAR(d.B()(0, 0), b / a * (std::exp(a * T) - 1.0), 1e-15);
  EXPECT_EQ(d.ts(), T);
  // Step response at the samples equals the continuous one.
  const Matrix y = lsim(d, Matrix::Ones(100, 1));
  for (Index k = 0; k < 100; ++k) EXPECT_NEAR(y(k, 0), b / -a * (1.0 - std::exp(a * T * k)), 1e-12);
}

TEST(Discretize, TustinMatchesFrequencyWarping) {
  const auto sys = random_stable(6, 2, 2, 11);
  const double T = 1e-3;
  const auto d = c2d(sys, T, DiscretizationMethod::kTustin);
  // H_d(e^{jωT}) = H_c(j 2/T tan(ωT/2)).
  for (double f : {1.0, 50.0, 200.0}) {
    const double w = 2 * M_PI * f;
    const double wc = 2.0 / T * std::tan(w * T / 2.0);
    const CMatrix Hd = dense_response(d, f);
    const CMatrix Hc = dense_response(sys, wc / (2 * M_PI));
    EXPECT_LT((Hd - Hc).norm(), 1e-10 * Hc.norm()) << f;
  }
  EXPECT_THROW(c2d(d, T), InvalidArgument);
  EXPECT_THROW(c2d(sys, 0.0), InvalidArgument);
}

TEST(Analysis, StructuralTestsFindTheHiddenModes) {
  // x1 controllable and observable (stable), x2 uncontrollable (unstable), x3 unobservable
  // (stable).
  Matrix A = Matrix::Zero(3, 3);
  A.diagonal() << -1.0, 2.0, -3.0;
  Matrix B(3, 1);
  B << 1, 0, 1;
  Matrix C(1, 3);
  C << 1, 1, 0;
  EXPECT_FALSE(is_controllable(A, B));
  EXPECT_FALSE(is_stabilizable(A, B));
  EXPECT_FALSE(is_observable(A, C));
  EXPECT_TRUE(is_detectable(A, C));
  const CVector unc = uncontrollable_modes(A, B);
  ASSERT_EQ(unc.size(), 1);
  EXPECT_NEAR(unc(0).real(), 2.0, 1e-12);
  const CVector uno = unobservable_modes(A, C);
  ASSERT_EQ(uno.size(), 1);
  EXPECT_NEAR(uno(0).real(), -3.0, 1e-12);
  const StateSpace sys(A, B, C, Matrix::Zero(1, 1));
  EXPECT_FALSE(is_stable(sys));
  const auto minimal = minimal_realization(sys);
  EXPECT_EQ(minimal.num_states(), 1);
  EXPECT_NEAR(minimal.A()(0, 0), -1.0, 1e-12);
  const Vector f = logspace_hz(0.1, 10.0, 5);
  EXPECT_LT(max_rel_diff(frequency_response(minimal, f), frequency_response(sys, f)), 1e-12);
}

TEST(Analysis, MinimalRealizationOfAnAppendedCopyKeepsTheResponse) {
  const auto g = random_stable(5, 2, 2, 21);
  const auto doubled = parallel(g, g);  // 10 states, McMillan degree 5
  const auto m = minimal_realization(doubled);
  EXPECT_EQ(m.num_states(), 5);
  const Vector f = logspace_hz(0.1, 10.0, 9);
  EXPECT_LT(max_rel_diff(frequency_response(m, f), frequency_response(doubled, f)), 1e-9);
}

TEST(Analysis, ModalFormIsBlockDiagonalWithTheSameResponse) {
  const auto g = random_stable(7, 2, 3, 5);
  const auto m = modal_form(g);
  // Off the 2×2 diagonal blocks everything is zero.
  for (Index j = 0; j < 7; ++j)
    for (Index i = 0; i < 7; ++i)
      if (std::abs(i - j) > 1) {
        EXPECT_EQ(m.A()(i, j), 0.0);
      }
  const Vector f = logspace_hz(0.1, 10.0, 9);
  EXPECT_LT(max_rel_diff(frequency_response(m, f), frequency_response(g, f)), 1e-9);
  const CVector p1 = poles(g), p2 = poles(m);
  for (Index i = 0; i < p1.size(); ++i) {
    double best = 1e300;
    for (Index j = 0; j < p2.size(); ++j) best = std::min(best, std::abs(p1(i) - p2(j)));
    EXPECT_LT(best, 1e-9 * std::abs(p1(i)));
  }
}

TEST(Frf, ConfidenceFactorMatchesClosedFormAndSimulation) {
  EXPECT_NEAR(confidence_radius_factor(2), std::sqrt(19.0), 1e-12);
  EXPECT_NEAR(confidence_radius_factor(100000), std::sqrt(-std::log(0.05)), 1e-4);
  EXPECT_THROW(confidence_radius_factor(1), InvalidArgument);
  // Monte Carlo: the mean of P circular complex Gaussian samples lies within factor·σ̂/√P of
  // the truth in 95 % of the trials, σ̂² the sample variance.
  std::mt19937 gen(3);
  std::normal_distribution<double> nd;
  const Index P = 5, trials = 40000;
  const double factor = confidence_radius_factor(P);
  Index inside = 0;
  for (Index t = 0; t < trials; ++t) {
    std::vector<Complex> x(P);
    Complex mean = 0;
    for (auto& v : x) {
      v = Complex(nd(gen), nd(gen));
      mean += v;
    }
    mean /= double(P);
    double var = 0;
    for (auto& v : x) var += std::norm(v - mean);
    var /= double(P - 1);
    if (std::abs(mean) <= factor * std::sqrt(var / double(P))) ++inside;
  }
  EXPECT_NEAR(double(inside) / trials, 0.95, 0.005);
}

TEST(Frf, SubsetKeepsCovarianceConsistent) {
  Vector f(2);
  f << 1.0, 2.0;
  std::vector<CMatrix> resp(2, CMatrix::Random(3, 2));
  FrfData frf(f, resp);
  std::vector<CMatrix> cov(2);
  for (auto& c : cov) {
    const CMatrix L = CMatrix::Random(6, 6);
    c = L * L.adjoint();
  }
  frf.set_covariance(cov);
  const FrfData s = frf.subset({1}, {2, 0});
  ASSERT_TRUE(s.has_covariance());
  EXPECT_EQ(s.at(0)(0, 0), frf.at(0)(2, 1));
  EXPECT_NEAR(s.variance(1)(1, 0), frf.variance(1)(0, 1), 1e-15);
  EXPECT_THROW(FrfData(Vector::LinSpaced(2, 2.0, 1.0), resp), InvalidArgument);
  EXPECT_THROW(frf.set_covariance({CMatrix::Identity(6, 6)}), InvalidArgument);
}

TEST(TimeRecord, ValidationNamesTheSignal) {
  TimeRecord rec;
  rec.fs_hz = 1000;
  rec.period = 100;
  rec.u = Matrix::Zero(300, 2);
  rec.y = Matrix::Zero(300, 3);
  EXPECT_NO_THROW(rec.validate());
  rec.y(5, 1) = std::nan("");
  try {
    rec.validate();
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("y:", 0), 0u) << e.what();
  }
  rec.y(5, 1) = 0;
  rec.period = 120;
  EXPECT_THROW(rec.validate(), InvalidArgument);
  rec.period = 100;
  rec.z = Matrix::Zero(299, 1);
  EXPECT_THROW(rec.validate(), InvalidArgument);
}

}  // namespace
}  // namespace poise
