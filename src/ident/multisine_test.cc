#include "poise/ident/multisine.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <unsupported/Eigen/FFT>

#include "poise/core/error.h"

namespace poise {
namespace {

CVector spectrum(const Vector& x) {
  Eigen::FFT<double> fft;
  std::vector<double> in(x.data(), x.data() + x.size());
  std::vector<Complex> out;
  fft.fwd(out, in);
  return Eigen::Map<CVector>(out.data(), static_cast<Index>(out.size()));
}

TEST(Multisine, EnergyOnlyOnItsLines) {
  for (LineSet set : {LineSet::kAll, LineSet::kOdd, LineSet::kRandomOdd}) {
    MultisineSpec spec;
    spec.fs_hz = 2000;
    spec.f0_hz = 2;
    spec.f_min_hz = 3;
    spec.f_max_hz = 200;
    spec.lines = set;
    spec.crest_iterations = 20;
    const Multisine ms = design_multisine(spec);
    ASSERT_EQ(ms.period, 1000);
    ASSERT_EQ(ms.signal.size(), 1000);
    const CVector X = spectrum(ms.signal);
    std::set<Index> lines(ms.line_bins.begin(), ms.line_bins.end());
    double on = 0.0, off = 0.0;
    for (Index k = 0; k <= ms.period / 2; ++k) {
      (lines.count(k) ? on : off) += std::norm(X(k));
    }
    EXPECT_GT(on, 0.0);
    EXPECT_LT(off, 1e-24 * on) << "energy off the lines";
    // Each line has its designed amplitude: |X(k)| = N·A/2.
    for (size_t l = 0; l < ms.line_bins.size(); ++l) {
      EXPECT_NEAR(std::abs(X(ms.line_bins[l])), 500.0 * ms.amplitudes(static_cast<Index>(l)),
                  1e-9 * 500.0 * ms.amplitudes.maxCoeff());
    }
    // Lines within the band, frequencies = bins·f0.
    EXPECT_GE(ms.line_freq_hz.minCoeff(), 3.0);
    EXPECT_LE(ms.line_freq_hz.maxCoeff(), 200.0);
    EXPECT_DOUBLE_EQ(ms.line_freq_hz(0), 2.0 * static_cast<double>(ms.line_bins[0]));
    // RMS scaling (default 1).
    EXPECT_NEAR(std::sqrt(ms.signal.squaredNorm() / 1000.0), 1.0, 1e-12);
  }
}

TEST(Multisine, LineSets) {
  MultisineSpec spec;
  spec.fs_hz = 1000;
  spec.f0_hz = 1;
  spec.f_min_hz = 1;
  spec.f_max_hz = 60;
  spec.lines = LineSet::kAll;
  EXPECT_EQ(design_multisine(spec).line_bins.size(), 60u);
  spec.lines = LineSet::kOdd;
  const auto odd = design_multisine(spec);
  EXPECT_EQ(odd.line_bins.size(), 30u);
  for (Index k : odd.line_bins) EXPECT_EQ(k % 2, 1);
  spec.lines = LineSet::kRandomOdd;
  const auto ro = design_multisine(spec);
  EXPECT_EQ(ro.line_bins.size(), 20u);  // one of every three odd lines left out
  for (size_t g = 0; g < 10; ++g) {
    int kept = 0;
    for (Index k : ro.line_bins)
      kept += (k >= static_cast<Index>(6 * g + 1) && k <= static_cast<Index>(6 * g + 5));
    EXPECT_EQ(kept, 2) << "group " << g;
  }
}

TEST(Multisine, LinearLowFrequencyEmphasisAndTable) {
  MultisineSpec spec;
  spec.fs_hz = 1000;
  spec.f_min_hz = 1;
  spec.f_max_hz = 101;
  spec.high_frequency_ratio = 0.2;
  const auto ms = design_multisine(spec);
  const Index L = ms.amplitudes.size();
  EXPECT_NEAR(ms.amplitudes(L - 1) / ms.amplitudes(0), 0.2, 1e-12);
  EXPECT_NEAR(ms.amplitudes(50) / ms.amplitudes(0), 1.0 - 0.8 * 0.5, 1e-12);  // at 51 Hz
  spec.amplitude_table = {{0.0, 1.0}, {50.0, 1.0}, {100.0, 0.0}};
  const auto tab = design_multisine(spec);
  EXPECT_NEAR(tab.amplitudes(74) / tab.amplitudes(0), 0.5, 1e-12);  // 75 Hz
  EXPECT_NEAR(tab.amplitudes(100), 0.0, 1e-15);                     // 101 Hz: beyond the table
  spec.amplitude_table.clear();
  spec.linear_low_frequency_emphasis = false;
  const auto flat = design_multisine(spec);
  EXPECT_NEAR(flat.amplitudes.maxCoeff() / flat.amplitudes.minCoeff(), 1.0, 1e-12);
}

TEST(Multisine, ScalingSeedSchroederAndCrestReduction) {
  MultisineSpec spec;
  spec.fs_hz = 10000;
  spec.linear_low_frequency_emphasis = false;
  spec.peak = 3.0;
  const auto a = design_multisine(spec);
  EXPECT_NEAR(a.signal.cwiseAbs().maxCoeff(), 3.0, 1e-12);
  const double rms = std::sqrt(a.signal.squaredNorm() / static_cast<double>(a.period));
  EXPECT_NEAR(a.crest_factor, 3.0 / rms, 1e-9);
  EXPECT_EQ(design_multisine(spec).signal, a.signal);  // deterministic for a seed
  spec.seed = 2;
  EXPECT_GT((design_multisine(spec).signal - a.signal).norm(), 1.0);
  spec.phase = PhaseKind::kSchroeder;
  const auto s = design_multisine(spec);
  EXPECT_LT(s.crest_factor, 2.0);  // flat Schroeder multisine: about 1.7
  spec.phase = PhaseKind::kRandom;
  spec.crest_iterations = 100;
  const auto c = design_multisine(spec);
  EXPECT_LT(c.crest_factor, a.crest_factor - 0.5);  // random phases typically give 3–4
  EXPECT_EQ(a.repeat(3).rows(), 3 * a.period);
  EXPECT_EQ(a.repeat(3).col(0).segment(a.period, a.period), a.signal);
}

TEST(Multisine, RefusesBadSpecs) {
  MultisineSpec spec;
  spec.f0_hz = 3;  // 10000/3 not an integer
  EXPECT_THROW(design_multisine(spec), InvalidArgument);
  spec = {};
  spec.f_max_hz = 6000;
  EXPECT_THROW(design_multisine(spec), InvalidArgument);
  spec = {};
  spec.rms = -1;
  EXPECT_THROW(design_multisine(spec), InvalidArgument);
  spec = {};
  spec.f_min_hz = 0.2;
  spec.f_max_hz = 0.5;  // no bin
  EXPECT_THROW(design_multisine(spec), InvalidArgument);
  spec = {};
  spec.amplitude_table = {{10.0, 1.0}, {5.0, 1.0}};
  try {
    design_multisine(spec);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("amplitude_table"), std::string::npos);
  }
}

}  // namespace
}  // namespace poise
