#include "poise/io/records.h"

#include <gtest/gtest.h>
#include <matio.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>

#include "poise/core/error.h"
#include "test_util.h"

namespace poise {
namespace {

namespace fs = std::filesystem;

fs::path records_dir() { return test::scratch_dir("records"); }

TimeRecord sample_record(Index periods = 3, Index N = 8) {
  std::mt19937_64 g(5);
  std::normal_distribution<double> nd;
  TimeRecord r;
  r.fs_hz = 1000;
  r.period = N;
  const Index n = periods * N;
  auto fill = [&](Index c) {
    Matrix M(n, c);
    for (Index i = 0; i < M.size(); ++i) M.data()[i] = nd(g);
    return M;
  };
  r.r = fill(1);
  r.u = fill(2);
  r.y = fill(3);
  r.z = fill(1);
  r.d = fill(1);
  r.u_channels = {{"ux", "u"}, {"uy", "u"}};
  r.y_channels = {{"s1", "y"}, {"s2", "y"}, {"s3", "y"}};
  r.z_channels = {{"poi", "z"}};
  r.d_channels = {{"hood", "d"}};
  r.excited = 2;  // hood
  r.position = std::array<double, 2>{0.0875, -0.075};
  return r;
}

void expect_same(const TimeRecord& a, const TimeRecord& b) {
  EXPECT_EQ(a.fs_hz, b.fs_hz);
  EXPECT_EQ(a.period, b.period);
  EXPECT_EQ(a.excited, b.excited);
  EXPECT_EQ(a.r, b.r);
  EXPECT_EQ(a.u, b.u);
  EXPECT_EQ(a.y, b.y);
  EXPECT_EQ(a.z, b.z);
  EXPECT_EQ(a.d, b.d);
  EXPECT_EQ(a.u_channels, b.u_channels);
  EXPECT_EQ(a.y_channels, b.y_channels);
  EXPECT_EQ(a.z_channels, b.z_channels);
  EXPECT_EQ(a.d_channels, b.d_channels);
  EXPECT_EQ(a.r_channels, b.r_channels);
  EXPECT_EQ(a.position, b.position);
}

TEST(Records, MatV5AndV73RoundTrip) {
  const TimeRecord r = sample_record();
  for (MatVersion v : {MatVersion::kV5, MatVersion::kV73}) {
    const fs::path p = records_dir() / (v == MatVersion::kV5 ? "rec5.mat" : "rec73.mat");
    write_time_record_mat(p, r, v);
    expect_same(read_time_record(p), r);
  }
}

TEST(Records, CsvRoundTrip) {
  const TimeRecord r = sample_record();
  const fs::path p = records_dir() / "rec.csv";
  write_time_record(p, r);
  expect_same(read_time_record(p), r);
}

// Several references in one record (two shakers: r N × 2, a column of zeros for one that was
// off), named or not: read–write–read is exact in MAT (v5, v7.3) and CSV, the CSV with one
// `r:<name>` column per reference and the plain `r` for a single unnamed one.
TEST(Records, SeveralReferenceColumnsRoundTrip) {
  TimeRecord r = sample_record();
  r.period = 0;
  r.excited.reset();
  std::mt19937_64 g(7);
  std::normal_distribution<double> nd;
  r.r.resize(r.num_samples(), 3);
  for (Index i = 0; i < r.r.size(); ++i) r.r.data()[i] = nd(g);
  r.r.col(1).setZero();
  const fs::path d = records_dir();
  const auto header = [](const fs::path& p) {
    std::ifstream in(p);
    std::string line;
    while (std::getline(in, line))
      if (!line.empty() && line[0] != '#') return line;
    return std::string();
  };
  for (const bool named : {false, true}) {
    r.r_channels.clear();
    if (named) r.r_channels = {{"shaker_a", "r"}, {"off", "r"}, {"shaker_b", "r"}};
    const std::string tag = named ? "named" : "unnamed";
    for (MatVersion v : {MatVersion::kV5, MatVersion::kV73}) {
      const fs::path p = d / ("refs_" + tag + (v == MatVersion::kV5 ? "5.mat" : "73.mat"));
      write_time_record_mat(p, r, v);
      const TimeRecord back = read_time_record(p);
      expect_same(back, r);
      write_time_record_mat(p, back, v);
      expect_same(read_time_record(p), back);
    }
    const fs::path p = d / ("refs_" + tag + ".csv");
    write_time_record(p, r);
    EXPECT_EQ(
        header(p).rfind(named ? "r:shaker_a,r:off,r:shaker_b,u:ux" : "r:r1,r:r2,r:r3,u:ux", 0), 0u)
        << header(p);
    const TimeRecord back = read_time_record(p);
    EXPECT_EQ(back.r, r.r);
    if (named) expect_same(back, r);
    ASSERT_EQ(back.r_channels.size(), 3u);
    EXPECT_EQ(back.r_channels[2].name, named ? "shaker_b" : "r3");
    EXPECT_EQ(back.r_channels[2].group, "r");
    write_time_record(p, back);
    expect_same(read_time_record(p), back);
  }
  // One unnamed reference stays the plain column `r`.
  const fs::path one = d / "refs_one.csv";
  write_time_record(one, sample_record());
  EXPECT_EQ(header(one).rfind("r,u:ux", 0), 0u) << header(one);
  // The MAT reader takes r N × nr; names that do not match its columns are refused.
  TimeRecord bad = r;
  bad.r_channels = {{"a", "r"}};
  EXPECT_THROW(write_time_record_mat(d / "refs_bad.mat", bad), InvalidArgument);
}

// A MAT-file with exactly the given variables (fs, period, u, y, r ...), written with matio.
void write_raw(const fs::path& p, const std::vector<std::pair<std::string, Matrix>>& vars,
               const std::string& excited = "") {
  mat_t* m = Mat_CreateVer(p.string().c_str(), nullptr, MAT_FT_MAT5);
  ASSERT_NE(m, nullptr);
  for (auto [name, M] : vars) {
    size_t dims[2] = {static_cast<size_t>(M.rows()), static_cast<size_t>(M.cols())};
    matvar_t* v = Mat_VarCreate(name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, M.data(), 0);
    Mat_VarWrite(m, v, MAT_COMPRESSION_NONE);
    Mat_VarFree(v);
  }
  if (!excited.empty()) {
    size_t dims[2] = {1, excited.size()};
    std::string s = excited;
    matvar_t* v = Mat_VarCreate("excited", MAT_C_CHAR, MAT_T_UINT8, 2, dims, s.data(), 0);
    Mat_VarWrite(m, v, MAT_COMPRESSION_NONE);
    Mat_VarFree(v);
  }
  Mat_Close(m);
}

void expect_refused(const fs::path& p, const std::string& what) {
  try {
    read_time_record(p);
    FAIL() << "accepted " << p;
  } catch (const InvalidArgument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(p.filename().string()), std::string::npos) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << msg;
  }
}

TEST(Records, BadMatFilesAreRefusedNamingTheVariable) {
  const Matrix fs = Matrix::Constant(1, 1, 1000), per = Matrix::Constant(1, 1, 8);
  const Matrix r = Matrix::Ones(24, 1), u = Matrix::Ones(24, 2), y = Matrix::Ones(24, 3);
  const fs::path d = records_dir();
  write_raw(d / "ok.mat", {{"fs", fs}, {"period", per}, {"r", r}, {"u", u}, {"y", y}}, "u2");
  EXPECT_EQ(*read_time_record(d / "ok.mat").excited, 1);
  write_raw(d / "missing_y.mat", {{"fs", fs}, {"period", per}, {"r", r}, {"u", u}});
  expect_refused(d / "missing_y.mat", "'y'");
  write_raw(d / "missing_fs.mat", {{"period", per}, {"r", r}, {"u", u}, {"y", y}});
  expect_refused(d / "missing_fs.mat", "'fs'");
  Matrix ynan = y;
  ynan(7, 2) = std::nan("");
  write_raw(d / "nan.mat", {{"fs", fs}, {"period", per}, {"r", r}, {"u", u}, {"y", ynan}});
  expect_refused(d / "nan.mat", "'y'");
  write_raw(d / "rows.mat",
            {{"fs", fs}, {"period", per}, {"r", r}, {"u", u}, {"y", Matrix::Ones(23, 3)}});
  expect_refused(d / "rows.mat", "'y'");
  // Several columns of r: several references (the multi-reference LPM).
  write_raw(d / "rcols.mat",
            {{"fs", fs}, {"period", per}, {"r", Matrix::Ones(24, 2)}, {"u", u}, {"y", y}});
  EXPECT_EQ(read_time_record(d / "rcols.mat").r.cols(), 2);
  write_raw(d / "rrows.mat",
            {{"fs", fs}, {"period", per}, {"r", Matrix::Ones(23, 2)}, {"u", u}, {"y", y}});
  expect_refused(d / "rrows.mat", "'r'");
  write_raw(d / "periods.mat",
            {{"fs", fs}, {"period", Matrix::Constant(1, 1, 7)}, {"r", r}, {"u", u}, {"y", y}});
  expect_refused(d / "periods.mat", "period");
  write_raw(d / "excited.mat", {{"fs", fs}, {"period", per}, {"r", r}, {"u", u}, {"y", y}}, "u9");
  expect_refused(d / "excited.mat", "excited");
  write_raw(d / "excited_idx.mat", {{"fs", fs},
                                    {"period", per},
                                    {"r", r},
                                    {"u", u},
                                    {"y", y},
                                    {"excited", Matrix::Constant(1, 1, 3)}});
  expect_refused(d / "excited_idx.mat", "excited");
  write_raw(d / "position.mat", {{"fs", fs},
                                 {"period", per},
                                 {"r", r},
                                 {"u", u},
                                 {"y", y},
                                 {"position", Matrix::Ones(1, 3)}});
  expect_refused(d / "position.mat", "'position'");
  Matrix pnan = Matrix::Zero(1, 2);
  pnan(1) = std::nan("");
  write_raw(d / "position_nan.mat",
            {{"fs", fs}, {"period", per}, {"r", r}, {"u", u}, {"y", y}, {"position", pnan}});
  expect_refused(d / "position_nan.mat", "position");
  write_raw(d / "position_ok.mat", {{"fs", fs},
                                    {"period", per},
                                    {"r", r},
                                    {"u", u},
                                    {"y", y},
                                    {"position", Matrix::Constant(2, 1, 0.1)}});
  EXPECT_EQ(read_time_record(d / "position_ok.mat").position, (std::array<double, 2>{0.1, 0.1}));
  { std::ofstream(d / "garbage.mat") << "not a mat file"; }
  EXPECT_THROW(read_time_record(d / "garbage.mat"), InvalidArgument);
  EXPECT_THROW(read_time_record(d / "does_not_exist.mat"), InvalidArgument);
}

TEST(Records, BadCsvFilesAreRefused) {
  const fs::path d = records_dir();
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(d / name) << text;
    return d / name;
  };
  expect_refused(write("nofs.csv", "# period = 2\nr,u:u1,y:y1\n1,2,3\n4,5,6\n"), "fs_hz");
  expect_refused(write("nan.csv", "# fs_hz = 100\n# period = 2\nr,u:u1,y:y1\n1,2,3\n4,nan,6\n"),
                 "not finite");
  expect_refused(write("short.csv", "# fs_hz = 100\n# period = 2\nr,u:u1,y:y1\n1,2,3\n4,5\n"),
                 "line 5");
  expect_refused(write("noy.csv", "# fs_hz = 100\n# period = 2\nr,u:u1\n1,2\n4,5\n"), "'y'");
  expect_refused(
      write("periods.csv", "# fs_hz = 100\n# period = 2\nr,u:u1,y:y1\n1,2,3\n4,5,6\n7,8,9\n"),
      "period");
  expect_refused(write("badcol.csv", "# fs_hz = 100\nr,q:u1,y:y1\n1,2,3\n"), "q:u1");
  expect_refused(write("rmixed.csv", "# fs_hz = 100\nr,r:a,u:u1,y:y1\n1,2,3,4\n"), "'r:<name>'");
  expect_refused(write("rtwice.csv", "# fs_hz = 100\nr,r,u:u1,y:y1\n1,2,3,4\n"), "'r'");
  const TimeRecord two =
      read_time_record(write("rtwo.csv", "# fs_hz = 100\nr:a,u:u1,r:b,y:y1\n1,2,3,4\n5,6,7,8\n"));
  EXPECT_EQ(two.r, (Matrix(2, 2) << 1, 3, 5, 7).finished());
  EXPECT_EQ(two.r_channels, (std::vector<Channel>{{"a", "r"}, {"b", "r"}}));
  expect_refused(write("pos1.csv", "# fs_hz = 100\n# position = 0.1\nr,u:u1,y:y1\n1,2,3\n"),
                 "'position'");
  expect_refused(write("pos2.csv", "# fs_hz = 100\n# position = 0.1, y\nr,u:u1,y:y1\n1,2,3\n"),
                 "'position'");
  expect_refused(write("pos3.csv", "# fs_hz = 100\n# position = 0.1, inf\nr,u:u1,y:y1\n1,2,3\n"),
                 "position");
  EXPECT_EQ(read_time_record(
                write("pos4.csv", "# fs_hz = 100\n# position = -0.1, 0.05\nr,u:u1,y:y1\n1,2,3\n"))
                .position,
            (std::array<double, 2>{-0.1, 0.05}));
  const TimeRecord ok = read_time_record(
      write("ok.csv", "# fs_hz = 100\n# period = 1\n# excited = 1\nr,u:a,y:b\n1,2,3\n4,5,6\n"));
  EXPECT_EQ(ok.num_samples(), 2);
  EXPECT_EQ(*ok.excited, 0);
  EXPECT_EQ(ok.u_channels[0].name, "a");
}

FrfEstimate sample_frf() {
  FrfEstimate e;
  Vector f(3);
  f << 1, 2, 3;
  std::vector<CMatrix> G, C;
  for (int k = 0; k < 3; ++k) {
    CMatrix g = CMatrix::Random(2, 3);
    G.push_back(g);
    CMatrix a = CMatrix::Random(6, 6);
    C.push_back(a * a.adjoint());
  }
  e.frf = FrfData(f, G, {{"u1", "u"}, {"u2", "u"}, {"d", "d"}}, {{"y1", "y"}, {"z", "z"}});
  e.frf.set_covariance(C);
  e.periods = 10;
  e.level = 0.95;
  e.radius_factor = confidence_radius_factor(10);
  e.fs_hz = 1000;
  e.noise_level = Matrix::Constant(2, 3, 1e-3);
  e.warnings = {"a warning"};
  return e;
}

TEST(Records, FrfJsonAndMatRoundTrip) {
  const FrfEstimate e = sample_frf();
  for (const char* name : {"frf.json", "frf.mat"}) {
    const fs::path p = records_dir() / name;
    save_frf(p, e);
    const FrfEstimate b = load_frf(p);
    EXPECT_EQ(b.frf.freq_hz(), e.frf.freq_hz()) << name;
    EXPECT_EQ(b.frf.inputs(), e.frf.inputs());
    EXPECT_EQ(b.frf.outputs(), e.frf.outputs());
    for (Index k = 0; k < 3; ++k) {
      EXPECT_LT((b.frf.at(k) - e.frf.at(k)).norm(), 1e-15);
      EXPECT_LT((b.frf.covariance(k) - e.frf.covariance(k)).norm(), 1e-14);
      EXPECT_LT((b.bound(k) - e.bound(k)).norm(), 1e-14);
    }
    EXPECT_EQ(b.periods, 10);
    EXPECT_DOUBLE_EQ(b.fs_hz, 1000);
    EXPECT_EQ(b.noise_level, e.noise_level);
  }
  EXPECT_THROW(load_frf(records_dir() / "frf.txt"), InvalidArgument);
}

TEST(Records, FrfOutputNoiseStdRoundTripAndOptional) {
  FrfEstimate e = sample_frf();
  e.output_noise_std = Vector(2);
  e.output_noise_std << 1.25e-9, 3.5e-10;
  e.noise_band_hz = Vector(2);
  e.noise_band_hz << 250.0, 499.0;
  for (const char* name : {"frf_noise.json", "frf_noise.mat"}) {
    const fs::path p = records_dir() / name;
    save_frf(p, e);
    const FrfEstimate b = load_frf(p);
    EXPECT_EQ(b.output_noise_std, e.output_noise_std) << name;
    EXPECT_EQ(b.noise_band_hz, e.noise_band_hz) << name;
  }
  // Files without the keys (written before they existed, or by the LPM) load with them empty.
  FrfEstimate old = sample_frf();
  for (const char* name : {"frf_old.json", "frf_old.mat"}) {
    const fs::path p = records_dir() / name;
    save_frf(p, old);
    const FrfEstimate b = load_frf(p);
    EXPECT_EQ(b.output_noise_std.size(), 0) << name;
    EXPECT_EQ(b.noise_band_hz.size(), 0) << name;
  }
  // One entry per output or the file is refused by the key's name.
  FrfEstimate bad = e;
  bad.output_noise_std = Vector::Constant(3, 1e-9);
  for (const char* name : {"frf_bad.json", "frf_bad.mat"}) {
    const fs::path p = records_dir() / name;
    save_frf(p, bad);
    try {
      load_frf(p);
      FAIL() << "accepted " << name;
    } catch (const InvalidArgument& err) {
      EXPECT_NE(std::string(err.what()).find("output_noise_std"), std::string::npos) << err.what();
    }
  }
}

// Output and input kinds: MAT variables y_kind / z_kind / input_kind and CSV header lines, read
// back; a bad word is refused by the file and the variable; the readers set the source.
TEST(Records, OutputAndInputKindsRoundTrip) {
  TimeRecord r = sample_record();
  r.y_kinds = {OutputKind::kAcceleration, OutputKind::kVelocity, OutputKind::kAcceleration};
  r.input_kind = InputKind::kMeasured;
  for (const char* name : {"kinds.mat", "kinds.csv"}) {
    const fs::path p = records_dir() / name;
    write_time_record(p, r);
    const TimeRecord b = read_time_record(p);
    EXPECT_EQ(b.y_kinds, r.y_kinds) << name;
    EXPECT_TRUE(b.z_kinds.empty()) << name;
    EXPECT_EQ(b.input_kind, InputKind::kMeasured) << name;
    EXPECT_EQ(b.source, p.string());
  }
  // One word for every column.
  const fs::path c = records_dir() / "one_kind.csv";
  {
    std::ofstream out(c);
    out << "# fs_hz = 1000\n# y_kind = acceleration\n# input_kind = zoh\nu:a,y:b,y:c\n1,2,3\n";
  }
  const TimeRecord one = read_time_record(c);
  EXPECT_EQ(one.y_kinds, std::vector<OutputKind>(2, OutputKind::kAcceleration));
  {
    std::ofstream out(c);
    out << "# fs_hz = 1000\n# y_kind = jerk\nu:a,y:b\n1,2\n";
  }
  const std::string msg = test::invalid_argument_message([&] { read_time_record(c); });
  EXPECT_NE(msg.find("one_kind.csv"), std::string::npos) << msg;
  EXPECT_NE(msg.find("y_kind"), std::string::npos) << msg;
  {
    std::ofstream out(c);
    out << "# fs_hz = 1000\n# y_kind = velocity, velocity, velocity\nu:a,y:b,y:c\n1,2,3\n";
  }
  EXPECT_NE(test::invalid_argument_message([&] { read_time_record(c); }).find("one per column"),
            std::string::npos);
}

// The FRF files name their unit, what the outputs measured, the input kind and the variance's
// source, and read them back.
TEST(Records, FrfFilesCarryUnitsAndKinds) {
  FrfEstimate e = sample_frf();
  e.output_kinds = {OutputKind::kAcceleration, OutputKind::kDisplacement};
  e.input_kind = InputKind::kMeasured;
  e.variance_source = FrfVarianceSource::kFreeLines;
  for (const char* name : {"kinds_frf.json", "kinds_frf.mat"}) {
    const fs::path p = records_dir() / name;
    save_frf(p, e);
    const FrfEstimate b = load_frf(p);
    EXPECT_EQ(b.output_kinds, e.output_kinds) << name;
    EXPECT_EQ(b.input_kind, InputKind::kMeasured) << name;
    EXPECT_EQ(b.variance_source, FrfVarianceSource::kFreeLines) << name;
  }
  std::ifstream in(records_dir() / "kinds_frf.json");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("\"unit\": \"m/N\""), std::string::npos);
}

// A MAT-file with the complex 3-D array G.
void write_frf_raw(const fs::path& p, const Vector& freq, Index no, Index ni, const CVector& g,
                   const std::vector<std::pair<std::string, std::vector<double>>>& real3 = {},
                   std::array<size_t, 3> real_dims = {0, 0, 0}) {
  mat_t* m = Mat_CreateVer(p.string().c_str(), nullptr, MAT_FT_MAT5);
  ASSERT_NE(m, nullptr);
  {
    Vector f = freq;
    size_t dims[2] = {static_cast<size_t>(f.size()), 1};
    matvar_t* v = Mat_VarCreate("freq_hz", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, f.data(), 0);
    Mat_VarWrite(m, v, MAT_COMPRESSION_NONE);
    Mat_VarFree(v);
  }
  {
    Vector re = g.real(), im = g.imag();
    mat_complex_split_t z{re.data(), im.data()};
    size_t dims[3] = {static_cast<size_t>(no), static_cast<size_t>(ni),
                      static_cast<size_t>(g.size() / (no * ni))};
    matvar_t* v = Mat_VarCreate("G", MAT_C_DOUBLE, MAT_T_DOUBLE, 3, dims, &z, MAT_F_COMPLEX);
    Mat_VarWrite(m, v, MAT_COMPRESSION_NONE);
    Mat_VarFree(v);
  }
  for (auto [name, data] : real3) {
    size_t dims[3] = {real_dims[0], real_dims[1], real_dims[2]};
    matvar_t* v = Mat_VarCreate(name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 3, dims, data.data(), 0);
    Mat_VarWrite(m, v, MAT_COMPRESSION_NONE);
    Mat_VarFree(v);
  }
  Mat_Close(m);
}

// An FRF measured elsewhere: freq_hz and G (p × m × K) alone, optional bound; default channels,
// a measured input, the 0 Hz line dropped; sizes that do not match refused by file and variable.
TEST(Records, FrfMatMeasuredElsewhere) {
  const fs::path d = records_dir();
  Vector f(4);
  f << 0.0, 1.0, 2.0, 3.0;
  CVector g(2 * 3 * 4);
  for (Index i = 0; i < g.size(); ++i) g(i) = Complex(1.0 + i, -0.5 * i);
  write_frf_raw(d / "ext.mat", f, 2, 3, g);
  const FrfEstimate e = load_frf(d / "ext.mat");
  ASSERT_EQ(e.frf.num_frequencies(), 3);
  EXPECT_EQ(e.frf.freq_hz()(0), 1.0);
  EXPECT_EQ(e.frf.at(0)(1, 2), g(1 + 2 * 2 + 6 * 1));
  EXPECT_EQ(e.frf.inputs()[2].name, "u3");
  EXPECT_EQ(e.frf.outputs()[1].group, "y");
  EXPECT_EQ(e.input_kind, InputKind::kMeasured);
  EXPECT_FALSE(e.frf.has_covariance());
  EXPECT_EQ(e.variance_source, FrfVarianceSource::kNone);
  EXPECT_EQ(e.warnings.size(), 1u);
  // Bounds: a diagonal covariance with the known-variance factor √(−ln 0.05).
  std::vector<double> b(2 * 3 * 4, 0.3);
  write_frf_raw(d / "ext_bound.mat", f, 2, 3, g, {{"bound", b}}, {2, 3, 4});
  const FrfEstimate eb = load_frf(d / "ext_bound.mat");
  ASSERT_TRUE(eb.frf.has_covariance());
  EXPECT_NEAR(eb.bound(0)(1, 1), 0.3, 1e-12);
  EXPECT_EQ(eb.variance_source, FrfVarianceSource::kGiven);
  // Mismatched sizes.
  const auto refused = [&](const fs::path& p, const std::string& what) {
    const std::string msg = test::invalid_argument_message([&] { load_frf(p); }, "accepted");
    EXPECT_NE(msg.find(p.filename().string()), std::string::npos) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << msg;
  };
  write_frf_raw(d / "ext_bad_g.mat", f.head(3), 2, 3, g);  // G has 4 lines, freq_hz 3
  refused(d / "ext_bad_g.mat", "variable 'G'");
  write_frf_raw(d / "ext_bad_bound.mat", f, 2, 3, g,
                {{"bound", std::vector<double>(3 * 2 * 4, 0.1)}}, {3, 2, 4});
  refused(d / "ext_bad_bound.mat", "variable 'bound'");
  Vector fdown = f;
  fdown(2) = 0.5;
  write_frf_raw(d / "ext_bad_freq.mat", fdown, 2, 3, g);
  refused(d / "ext_bad_freq.mat", "freq_hz");
}

TEST(Records, ModelJsonRoundTripAndMat) {
  Matrix A(2, 2), B(2, 3), C(2, 2), D = Matrix::Zero(2, 3);
  A << 0, 1, -4, -0.1;
  B << 0, 0, 0, 1, 2, 3;
  C << 1, 0, 0.5, 0;
  const StandardPlant m(StateSpace(A, B, C, D, 0.0, {{"u1", "u"}, {"u2", "u"}, {"d", "d"}},
                                   {{"y1", "y"}, {"z", "z"}}));
  FitReport rep;
  rep.modes.push_back({0.3, 0.01, Vector::Ones(3), Vector::Ones(2)});
  rep.rms_relative_error = Matrix::Zero(2, 3);
  const fs::path p = records_dir() / "model.json";
  save_model(p, m, &rep);
  const StandardPlant b = load_model_json(p);
  EXPECT_EQ(b.system().A(), A);
  EXPECT_EQ(b.system().B(), B);
  EXPECT_EQ(b.nd(), 1);
  EXPECT_EQ(b.nz(), 1);
  save_model(records_dir() / "model.mat", m, &rep);
  const StandardPlant c = load_model(records_dir() / "model.mat");
  EXPECT_EQ(c.system().A(), A);
  EXPECT_EQ(c.system().B(), B);
  EXPECT_EQ(c.system().C(), C);
  EXPECT_EQ(c.system().inputs()[2].name, "d");
  EXPECT_EQ(c.system().outputs()[1].group, "z");
  EXPECT_EQ(c.nu(), 2);
  EXPECT_EQ(c.ny(), 1);
}

TEST(Records, ModelMatWithoutGroupsIsRefusedByName) {
  // A MAT-file with A, B, C, D only: the groups (which inputs are u and d) cannot be guessed.
  const fs::path p = records_dir() / "model_nogroups.mat";
  mat_t* mat = Mat_CreateVer(p.string().c_str(), nullptr, MAT_FT_MAT5);
  ASSERT_NE(mat, nullptr);
  for (const char* name : {"A", "B", "C", "D"}) {
    double v = 1.0;
    size_t dims[2] = {1, 1};
    matvar_t* var = Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, &v, 0);
    Mat_VarWrite(mat, var, MAT_COMPRESSION_NONE);
    Mat_VarFree(var);
  }
  Mat_Close(mat);
  try {
    load_model(p);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("input_groups"), std::string::npos) << e.what();
  }
}

// The damaged record of the hardening issue: a ~20 KB MAT v5 record with a few bytes inserted
// near its end. It is refused before matio allocates (it once took 32 s and 2.2 GB), naming
// the file.
TEST(Records, MatRecordWithBytesInsertedNearItsEndIsRefusedAtOnce) {
  const fs::path good = records_dir() / "inserted_good.mat",
                 bad = records_dir() / "inserted_bad.mat";
  write_time_record_mat(good, sample_record(100, 3));
  std::ifstream in(good, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(bytes.size(), 5000u);
  for (size_t at : {bytes.size() - 40, bytes.size() - 300, bytes.size() / 2}) {
    std::string b = bytes;
    b.insert(at, "\x13\x37\x00\xff\x7f");
    std::ofstream(bad, std::ios::binary) << b;
    try {
      read_time_record(bad);
      ADD_FAILURE() << "a record with bytes inserted at " << at << " was read";
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find("inserted_bad.mat"), std::string::npos) << e.what();
    }
  }
}

// A sparse variable poise does not ask for is read past; the same file with the sparse array's
// row-index tag claiming 800 MB (a fuzzer's find: matio allocated by that count) is refused.
TEST(Records, SparseVariableIsCheckedBeforeMatioAllocatesItsParts) {
  const fs::path good = records_dir() / "sparse_good.mat", bad = records_dir() / "sparse_bad.mat";
  write_time_record_mat(good, sample_record(20, 2));
  {
    mat_t* m = Mat_Open(good.string().c_str(), MAT_ACC_RDWR);
    ASSERT_NE(m, nullptr);
    std::array<mat_uint32_t, 2> ir = {0, 2};
    std::array<mat_uint32_t, 3> jc = {0, 1, 2};
    std::array<double, 2> values = {1.5, -2.0};
    mat_sparse_t sp{};
    sp.nzmax = 2;
    sp.ir = ir.data();
    sp.nir = 2;
    sp.jc = jc.data();
    sp.njc = 3;
    sp.ndata = 2;
    sp.data = values.data();
    size_t dims[2] = {3, 2};
    matvar_t* v = Mat_VarCreate("sparse_extra", MAT_C_SPARSE, MAT_T_DOUBLE, 2, dims, &sp,
                                MAT_F_DONT_COPY_DATA);
    ASSERT_NE(v, nullptr);
    ASSERT_EQ(Mat_VarWrite(m, v, MAT_COMPRESSION_NONE), 0);
    v->data = nullptr;  // the parts are this test's
    Mat_VarFree(v);
    Mat_Close(m);
  }
  expect_same(read_time_record(good), sample_record(20, 2));
  std::ifstream in(good, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t name = bytes.find("sparse_extra");
  ASSERT_NE(name, std::string::npos);
  // The name element (8-byte tag, 12 bytes padded to 16) is followed by the row indices' tag.
  const size_t ir_tag = name + 16;
  ASSERT_TRUE(bytes[ir_tag] == 5 || bytes[ir_tag] == 6);  // miINT32 or (matio's) miUINT32
  const std::uint32_t huge = 0x30000008;
  std::memcpy(&bytes[ir_tag + 4], &huge, 4);
  std::ofstream(bad, std::ios::binary) << bytes;
  expect_refused(bad, "row indices");
}

// 400 random mutations (byte flips, insertions, deletions, truncations) of a MAT and a CSV
// record: each is read or refused with InvalidArgument; nothing else escapes (under make
// sanitize: no memory error either).
TEST(Records, RandomMutationsAreReadOrRefusedByName) {
  const fs::path mat = records_dir() / "mutant_src.mat", csv = records_dir() / "mutant_src.csv";
  write_time_record_mat(mat, sample_record(6, 8));
  write_time_record_csv(csv, sample_record(6, 8));
  std::mt19937_64 g(11);
  int refused = 0;
  for (const fs::path& src : {mat, csv}) {
    std::ifstream in(src, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const fs::path out = records_dir() / ("mutant" + src.extension().string());
    for (int k = 0; k < 200; ++k) {
      std::string b = bytes;
      const int edits = 1 + static_cast<int>(g() % 4);
      for (int e = 0; e < edits && !b.empty(); ++e) {
        const size_t at = g() % b.size();
        switch (g() % 4) {
          case 0:
            b[at] = static_cast<char>(g());
            break;
          case 1:
            b.insert(at, 1 + g() % 8, static_cast<char>(g()));
            break;
          case 2:
            b.erase(at, 1 + g() % 8);
            break;
          default:
            b.resize(at);
            break;
        }
      }
      std::ofstream(out, std::ios::binary | std::ios::trunc) << b;
      try {
        read_time_record(out);
      } catch (const InvalidArgument& e) {
        ++refused;
        EXPECT_NE(std::string(e.what()).find(out.filename().string()), std::string::npos)
            << e.what();
      } catch (const std::exception& e) {
        ADD_FAILURE() << "mutation " << k << " of " << src.filename() << ": " << e.what();
      }
    }
  }
  EXPECT_GT(refused, 200);  // most mutations break the file; some only change a value
}

}  // namespace
}  // namespace poise

namespace poise {
namespace {

// A moving record: the POI and the hood at a position per sample, in MAT (an N × 2 `position`)
// and CSV (the columns position:x and position:y), read back bit for bit; shapes that are
// neither a point nor one row per sample are refused by name.
TEST(Records, MovingRecordsRoundTripAndBadShapesAreRefused) {
  const fs::path d = records_dir();
  TimeRecord r = sample_record();
  r.position.reset();
  r.positions.resize(r.num_samples(), 2);
  for (Index k = 0; k < r.num_samples(); ++k) {
    r.positions(k, 0) = -0.1 + 0.01 * static_cast<double>(k) / 3.0;
    r.positions(k, 1) = 0.05 - 1e-3 * static_cast<double>(k);
  }
  for (const char* name : {"moving.mat", "moving.csv"}) {
    write_time_record(d / name, r);
    const TimeRecord b = read_time_record(d / name);
    expect_same(r, b);
    EXPECT_EQ(b.positions, r.positions) << name;
    EXPECT_FALSE(b.position) << name;
  }
  TimeRecord both = r;
  both.position = std::array<double, 2>{0.0, 0.0};
  EXPECT_THROW(write_time_record(d / "both.mat", both), InvalidArgument);
  EXPECT_FALSE(fs::exists(d / "both.mat"));

  const Index N = r.num_samples();
  write_raw(d / "moving_rows.mat", {{"fs", Matrix::Constant(1, 1, 1000)},
                                    {"u", r.u},
                                    {"y", r.y},
                                    {"position", Matrix::Zero(N - 1, 2)}});
  expect_refused(d / "moving_rows.mat", "'position'");
  Matrix pn = r.positions;
  pn(3, 1) = std::nan("");
  write_raw(d / "moving_nan.mat",
            {{"fs", Matrix::Constant(1, 1, 1000)}, {"u", r.u}, {"y", r.y}, {"position", pn}});
  expect_refused(d / "moving_nan.mat", "position");
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(d / name) << text;
    return d / name;
  };
  expect_refused(write("moving1.csv", "# fs_hz = 100\nu:u1,y:y1,position:x\n1,2,3\n"),
                 "position:y");
  expect_refused(write("moving2.csv",
                       "# fs_hz = 100\n# position = 0, 0\nu:u1,y:y1,position:x,position:y\n"
                       "1,2,3,4\n"),
                 "not both");
  const TimeRecord ok = read_time_record(
      write("moving3.csv", "# fs_hz = 100\nposition:y,u:u1,y:y1,position:x\n1,2,3,4\n5,6,7,8\n"));
  EXPECT_EQ(ok.positions, (Matrix(2, 2) << 4, 1, 8, 5).finished());
}

}  // namespace
}  // namespace poise
