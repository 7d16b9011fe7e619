#include "poise/ident/stabilization.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "../../tests/support/modal_body.h"
#include "poise/core/discretize.h"
#include "poise/core/error.h"
#include "poise/ident/model_order.h"

namespace poise {
namespace {

namespace tbody = testing_body;

// The ZOH-sampled FRF of a body on its multisine lines, with circular complex noise of
// standard deviation rel·|P_ij(f_k)| + floor·max|P| per element and that variance as the
// covariance (noise 0: exact, no covariance).
FrfEstimate body_frf(const tbody::BodySpec& s, double rel, std::uint64_t seed = 3) {
  const Index K = static_cast<Index>(std::floor((s.f_max_hz - s.f_min_hz) / s.f0_hz + 1e-9)) + 1;
  const Vector f =
      Vector::LinSpaced(K, s.f_min_hz, s.f_min_hz + s.f0_hz * static_cast<double>(K - 1));
  const FrfData exact = frequency_response(c2d(tbody::body_plant(s).system(), 1.0 / s.fs_hz), f);
  FrfEstimate est;
  est.fs_hz = s.fs_hz;
  est.periods = 8;
  est.radius_factor = confidence_radius_factor(est.periods, est.level);
  if (rel <= 0.0) {
    est.frf = exact;
    return est;
  }
  std::mt19937_64 gen(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<CMatrix> G, cov;
  for (Index k = 0; k < K; ++k) {
    CMatrix g = exact.at(k);
    const Index pm = g.size();
    CMatrix c = CMatrix::Zero(pm, pm);
    for (Index i = 0; i < pm; ++i) {
      const double sigma = rel * std::abs(g.data()[i]);
      g.data()[i] += sigma / std::sqrt(2.0) * Complex(normal(gen), normal(gen));
      c(i, i) = sigma * sigma;
    }
    G.push_back(g);
    cov.push_back(c);
  }
  est.frf = FrfData(f, G, exact.inputs(), exact.outputs());
  est.frf.set_covariance(cov);
  return est;
}

// Every true mode has a diagram mode within @p tol (relative); returns the number of extra
// modes (diagram modes matched by no true mode).
Index check_modes(const StabilizationDiagram& sd, const tbody::BodySpec& s, double tol) {
  std::vector<bool> used(sd.modes.size(), false);
  for (size_t i = 0; i < s.freq_hz.size(); ++i) {
    const double f = s.freq_hz[i];
    double best = INFINITY;
    size_t bj = 0;
    for (size_t j = 0; j < sd.modes.size(); ++j) {
      const double e = std::abs(sd.clusters[static_cast<size_t>(sd.modes[j])].freq_hz - f) / f;
      if (e < best && !used[j]) best = e, bj = j;
    }
    EXPECT_LT(best, tol) << s.name << ": true mode " << f << " Hz";
    if (best < tol) used[bj] = true;
  }
  Index extra = 0;
  for (bool u : used) extra += u ? 0 : 1;
  return extra;
}

TEST(Stabilization, FindsEveryModeOfAnExactTenModeFrf) {
  const tbody::BodySpec s = tbody::body10();
  const StabilizationDiagram sd = stabilization_diagram(body_frf(s, 0.0));
  EXPECT_EQ(sd.references, s.nu + 1 <= s.ny + 1 ? s.nu + 1 : s.ny + 1);
  EXPECT_LE(check_modes(sd, s, 1e-4), 2) << sd.rule;
}

TEST(Stabilization, FindsEveryModeOfANoisyTenModeFrf) {
  const tbody::BodySpec s = tbody::body10();
  const StabilizationDiagram sd = stabilization_diagram(body_frf(s, 1e-3));
  EXPECT_LE(check_modes(sd, s, 1e-3), 2) << sd.rule;
}

TEST(Stabilization, FindsEveryModeOfANoisyTwentyModeFrf) {
  const tbody::BodySpec s = tbody::body20();
  const StabilizationDiagram sd = stabilization_diagram(body_frf(s, 1e-3));
  EXPECT_LE(check_modes(sd, s, 1e-3), 2) << sd.rule;
}

TEST(Stabilization, NoModeAtOrAboveNyquist) {
  tbody::BodySpec s = tbody::body10();
  FrfEstimate est = body_frf(s, 1e-3);
  est.fs_hz = 700.0;  // claims a rate whose Nyquist frequency lies inside the band
  const StabilizationDiagram sd = stabilization_diagram(est);
  EXPECT_LE(sd.allowed_hz[1], 350.0);
  for (const DiagramPole& p : sd.poles) {
    if (p.physical) {
      EXPECT_LT(p.freq_hz, 350.0);
    }
  }
  for (Index c : sd.modes) EXPECT_LT(sd.clusters[static_cast<size_t>(c)].freq_hz, 350.0);
}

TEST(Stabilization, RefusesBadOptionsAndTooFewLines) {
  const FrfEstimate est = body_frf(tbody::body10(), 0.0);
  StabilizationOptions o;
  o.min_mac = 1.5;
  EXPECT_THROW(stabilization_diagram(est, o), InvalidArgument);
  o = {};
  o.f_min_hz = 100.0;
  o.f_max_hz = 104.0;
  EXPECT_THROW(stabilization_diagram(est, o), InvalidArgument);
}

// Two modes 0.5 % apart at 0.5 % damping (half-power bands of 1 % overlap), between two others,
// on the body's shapes: the fitted modes of the whole order search within `tol` of each true
// mode, and the number of fitted modes within 2 % of the pair's centre.
struct PairResult {
  bool all_found = true;
  Index near_pair = 0;
};
PairResult close_pair(Index nu, Index ny, double sep, double f0, double rel, double tol) {
  tbody::BodySpec s = tbody::body10();
  s.nu = nu;
  s.ny = ny;
  s.rigid = std::min<Index>(nu, 3);
  s.freq_hz = {80.0, 120.0, 120.0 * (1.0 + sep), 200.0};
  s.damping = {0.008, 0.005, 0.005, 0.008};
  s.f0_hz = f0;
  s.f_min_hz = 20.0;
  s.f_max_hz = 300.0;
  const OrderSearchResult r = select_model_order(body_frf(s, rel));
  PairResult out;
  for (double f : s.freq_hz) {
    double best = INFINITY;
    for (const FittedMode& m : r.chosen().report.modes)
      best = std::min(best, std::abs(m.freq_hz - f) / f);
    out.all_found = out.all_found && best < tol;
  }
  for (const FittedMode& m : r.chosen().report.modes)
    out.near_pair += std::abs(m.freq_hz - 120.3) < 0.02 * 120.3 ? 1 : 0;
  return out;
}

// With shapes that differ between the two modes (3 actuators and 4 sensors of the body), the
// pair is resolved from 2 Hz lines at 1 % noise (and so is a pair 0.1 % apart); within 0.05 %.
TEST(OrderSearch, ClosePairResolvedByDistinctShapes) {
  const PairResult half = close_pair(3, 4, 0.005, 2.0, 1e-2, 5e-4);
  EXPECT_TRUE(half.all_found);
  EXPECT_EQ(half.near_pair, 2);
  const PairResult tenth = close_pair(3, 4, 0.001, 2.0, 1e-2, 5e-4);
  EXPECT_TRUE(tenth.all_found);
  EXPECT_EQ(tenth.near_pair, 2);
}

// On one channel the shapes cannot tell the two modes apart and the resolution must: the limit.
// At 1 Hz lines (1 % noise) the pair is fitted as one mode between them; at 0.1 Hz lines and
// 0.1 % noise both are found within 0.05 % (docs/identification.md, "Close pairs").
TEST(OrderSearch, ClosePairOnOneChannelNeedsFineLines) {
  const PairResult coarse = close_pair(1, 1, 0.005, 1.0, 1e-2, 5e-4);
  EXPECT_FALSE(coarse.all_found);
  EXPECT_EQ(coarse.near_pair, 1);
  const PairResult fine = close_pair(1, 1, 0.005, 0.1, 1e-3, 5e-4);
  EXPECT_TRUE(fine.all_found);
  EXPECT_EQ(fine.near_pair, 2);
}

// The other basis: a ZOH-sampled FRF fitted in the continuous basis gets a warning that the
// ZOH equivalent fits decisively better (and says to check input_kind); fitted in its own basis,
// none.
TEST(OrderSearch, SaysWhenTheOtherBasisFitsDecisivelyBetter) {
  tbody::BodySpec s = tbody::body10();
  s.freq_hz = {80.0, 200.0};
  s.damping = {0.01, 0.01};
  const FrfEstimate est = body_frf(s, 1e-3);
  const auto warned = [](const OrderSearchResult& r) {
    for (const std::string& w : r.chosen().report.warnings)
      if (w.find("the other basis, the ZOH equivalent") != std::string::npos &&
          w.find("input_kind") != std::string::npos)
        return true;
    return false;
  };
  OrderSearchOptions o;
  EXPECT_FALSE(warned(select_model_order(est, o)));
  o.fit.sampled_zoh = false;
  EXPECT_TRUE(warned(select_model_order(est, o)));
}

}  // namespace
}  // namespace poise
