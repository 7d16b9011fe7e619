// UFF datasets 58 and 58b: a known FRF written (ASCII, binary, single precision, as
// accelerations) and read back; a hand-written real, uneven record; truncated and inconsistent
// files refused by name.
#include "poise/io/uff.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "poise/core/error.h"
#include "poise/io/records.h"
#include "test_util.h"

namespace poise {
namespace {

namespace fs = std::filesystem;

fs::path uff_dir() { return test::scratch_dir("uff"); }

UffWriteOptions written(bool binary, bool single = false, std::vector<OutputKind> kinds = {}) {
  UffWriteOptions o;
  o.binary = binary;
  o.single_precision = single;
  o.kinds = std::move(kinds);
  return o;
}

// A 3 × 2 FRF of a mass-spring-like shape on the lines 0.5, 1.0, … Hz (exact in E13.5).
FrfEstimate known_frf(Index K = 40, bool even = true) {
  Vector f(K);
  for (Index k = 0; k < K; ++k) f(k) = even ? 0.5 * (k + 1) : 0.5 * (k + 1) + 0.25 * (k % 3 == 0);
  std::vector<CMatrix> G;
  for (Index k = 0; k < K; ++k) {
    const Complex s(0.0, 2.0 * M_PI * f(k));
    CMatrix g(3, 2);
    for (Index i = 0; i < 3; ++i)
      for (Index j = 0; j < 2; ++j)
        g(i, j) = (1.0 + 0.3 * i - 0.2 * j) / (s * s + 0.8 * s + 400.0 * (1 + i + j));
    G.push_back(g);
  }
  FrfEstimate e;
  e.frf = FrfData(f, G, {{"f1", "u"}, {"f2", "u"}}, {{"a1", "y"}, {"a2", "y"}, {"a3", "y"}});
  return e;
}

double max_rel_error(const FrfEstimate& a, const FrfEstimate& b) {
  double e = 0.0;
  for (Index k = 0; k < a.frf.num_frequencies(); ++k)
    e = std::max(e, (a.frf.at(k) - b.frf.at(k)).norm() / b.frf.at(k).norm());
  return e;
}

TEST(Uff, AsciiAndBinaryRoundTrip) {
  const FrfEstimate e = known_frf();
  struct Case {
    const char* name;
    UffWriteOptions o;
    double tol;
  };
  for (const Case& c :
       {Case{"ascii.uff", written(false), 1e-11}, Case{"binary.uff", written(true), 1e-15},
        Case{"single.uff", written(false, true), 2e-5},
        Case{"binary_single.uff", written(true, true), 1e-6}}) {
    const fs::path p = uff_dir() / c.name;
    save_frf_uff(p, e, c.o);
    const FrfEstimate b = load_frf(p);
    ASSERT_EQ(b.frf.num_frequencies(), e.frf.num_frequencies()) << c.name;
    ASSERT_EQ(b.frf.num_outputs(), 3) << c.name;
    ASSERT_EQ(b.frf.num_inputs(), 2) << c.name;
    EXPECT_LT((b.frf.freq_hz() - e.frf.freq_hz()).cwiseAbs().maxCoeff(), 1e-9) << c.name;
    EXPECT_LT(max_rel_error(b, e), c.tol) << c.name;
    EXPECT_EQ(b.frf.outputs()[2].name, "3:+1");
    EXPECT_EQ(b.frf.inputs()[1].name, "2:+1");
    EXPECT_EQ(b.input_kind, InputKind::kMeasured);
    EXPECT_EQ(b.variance_source, FrfVarianceSource::kNone);
    EXPECT_EQ(b.output_kinds, std::vector<OutputKind>(3, OutputKind::kDisplacement)) << c.name;
  }
  // Uneven abscissa (6 significant digits in ASCII, E13.5).
  const FrfEstimate u = known_frf(20, false);
  save_frf_uff(uff_dir() / "uneven.uff", u);
  const FrfEstimate ub = load_frf(uff_dir() / "uneven.uff");
  EXPECT_LT((ub.frf.freq_hz() - u.frf.freq_hz()).cwiseAbs().maxCoeff(), 1e-4);
}

// Accelerations and velocities per force in the file: read back in displacement per force.
TEST(Uff, AccelerationAndVelocityAreConvertedToDisplacement) {
  const FrfEstimate e = known_frf();
  const std::vector<OutputKind> kinds = {OutputKind::kAcceleration, OutputKind::kVelocity,
                                         OutputKind::kDisplacement};
  for (bool binary : {false, true}) {
    const fs::path p = uff_dir() / (binary ? "acc_binary.uff" : "acc.uff");
    save_frf_uff(p, e, written(binary, false, kinds));
    const FrfEstimate b = load_frf_uff(p);
    EXPECT_EQ(b.output_kinds, kinds);
    EXPECT_LT(max_rel_error(b, e), binary ? 1e-14 : 1e-10);
  }
}

// A real, uneven, single-precision record written by hand (6E13.5: x, y pairs), 1 × 1, with a
// 0 Hz line, preceded by a units dataset (164) that is skipped.
TEST(Uff, HandWrittenRealUnevenRecord) {
  const fs::path p = uff_dir() / "real.unv";
  std::ofstream(p) << "    -1\n   164\n         1SI\n    -1\n"
                   << "    -1\n    58\nid1\nid2\nid3\nid4\nid5\n"
                   << "    4         1    1         0       NONE         7   3       NONE"
                      "         9   3\n"
                   << "         2         4         0  0.00000E+00  0.00000E+00  0.00000E+00\n"
                   << "        18    0    0    0 Frequency            Hz\n"
                   << "         8    1    0    0 Displacement         m\n"
                   << "        13    0    1    0 Force                N\n"
                   << "         0    0    0    0 NONE                 NONE\n"
                   << "  0.00000E+00  9.00000E+00  1.00000E+00  2.50000E-01  2.00000E+00 "
                      "-1.25000E-01\n"
                   << "  4.00000E+00  6.25000E-02\n"
                   << "    -1\n";
  const FrfEstimate e = load_frf(p);
  ASSERT_EQ(e.frf.num_frequencies(), 3);  // 0 Hz dropped
  EXPECT_EQ(e.frf.freq_hz()(2), 4.0);
  EXPECT_EQ(e.frf.at(1)(0, 0), Complex(-0.125, 0.0));
  EXPECT_EQ(e.frf.outputs()[0].name, "7:+3");
  EXPECT_EQ(e.frf.inputs()[0].name, "9:+3");
  ASSERT_EQ(e.warnings.size(), 1u);
}

TEST(Uff, TruncatedAndInconsistentFilesAreRefusedByName) {
  const FrfEstimate e = known_frf(10);
  const fs::path a = uff_dir() / "whole.uff", b = uff_dir() / "whole_binary.uff";
  save_frf_uff(a, e);
  save_frf_uff(b, e, written(true));
  const auto text = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  const auto refused = [](const fs::path& p, const std::string& contents, const std::string& what) {
    std::ofstream(p, std::ios::binary) << contents;
    const std::string msg = test::invalid_argument_message([&] { load_frf(p); }, "accepted");
    EXPECT_NE(msg.find(p.filename().string()), std::string::npos) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << p << ": " << msg;
  };
  const std::string ta = text(a), tb = text(b);
  // Cut in the data of the last record, in a header, in the binary payload.
  refused(uff_dir() / "cut_data.uff", ta.substr(0, ta.size() - 40), "truncated");
  refused(uff_dir() / "cut_header.uff", ta.substr(0, ta.find("NONE") + 2), "truncated");
  refused(uff_dir() / "cut_binary.uff", tb.substr(0, tb.size() - 100), "truncated");
  // A record left out: its pair is missing.
  const std::size_t second = ta.find("    -1\n    58", 10);
  const std::size_t third = ta.find("    -1\n    58", second + 10);
  refused(uff_dir() / "missing_pair.uff", ta.substr(0, second) + ta.substr(third),
          "no record for response 2:+1 / reference 1:+1");
  // A record twice.
  refused(uff_dir() / "twice.uff", ta + ta.substr(0, second), "appears twice");
  // A number that cannot be read, named with its line.
  std::string bad = ta;
  bad.replace(bad.find("E", bad.find("    -1", bad.find("Force")) - 30), 1, "X");
  refused(uff_dir() / "bad_number.uff", bad, "is not a number");
  // Not a UFF file at all; no FRF record.
  refused(uff_dir() / "junk.uff", "hello\n", "expected '-1'");
  refused(uff_dir() / "empty.uff", "", "no dataset-58 record");
  // Records on different abscissas.
  save_frf_uff(uff_dir() / "shifted_part.uff", known_frf(11));
  const std::string tc = text(uff_dir() / "shifted_part.uff");
  refused(uff_dir() / "abscissa.uff",
          ta.substr(0, second) + tc.substr(tc.find("    -1\n    58", 10)),
          "lines, the first record has 10");
}

// Random edits of an ASCII and a binary file (bytes changed, inserted, erased, the file cut):
// each is read or refused with an InvalidArgument naming the file, never anything else.
TEST(Uff, RandomMutationsAreReadOrRefusedByName) {
  const fs::path a = uff_dir() / "mutant_src.uff", b = uff_dir() / "mutant_src_binary.uff";
  save_frf_uff(a, known_frf(6));
  save_frf_uff(b, known_frf(6), written(true));
  std::mt19937_64 g(17);
  int refused = 0, total = 0;
  for (const fs::path& src : {a, b}) {
    std::ifstream in(src, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const fs::path out = uff_dir() / "mutant.uff";
    for (int k = 0; k < 400; ++k) {
      std::string m = bytes;
      const int edits = 1 + static_cast<int>(g() % 4);
      for (int e = 0; e < edits && !m.empty(); ++e) {
        const size_t at = g() % m.size();
        switch (g() % 5) {
          case 0:
            m[at] = static_cast<char>(g());
            break;
          case 1:
            m[at] = "0123456789-+. E\n"[g() % 16];  // plausible characters
            break;
          case 2:
            m.insert(at, 1 + g() % 8, static_cast<char>(g()));
            break;
          case 3:
            m.erase(at, 1 + g() % 8);
            break;
          default:
            m.resize(at);
            break;
        }
      }
      std::ofstream(out, std::ios::binary | std::ios::trunc) << m;
      ++total;
      try {
        load_frf_uff(out);
      } catch (const InvalidArgument& e) {
        ++refused;
        EXPECT_NE(std::string(e.what()).find(out.filename().string()), std::string::npos)
            << e.what();
      } catch (const std::exception& e) {
        ADD_FAILURE() << "mutation " << k << " of " << src.filename() << ": " << e.what();
      }
    }
  }
  EXPECT_GT(refused, total / 2);  // most edits break the file; some only change a value
}

}  // namespace
}  // namespace poise
