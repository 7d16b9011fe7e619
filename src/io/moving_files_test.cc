// Position models and scheduled observers in files, and the scheduled observer's C header
// compiled and run against the library along a moving record.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>

#include "poise/core/error.h"
#include "poise/io/export_c.h"
#include "poise/io/observer_file.h"
#include "poise/io/position_model_file.h"
#include "poise/pipeline/moving.h"
#include "test_util.h"

namespace poise {
namespace {

namespace fs = std::filesystem;

// The shape of the observer tests' plant (heave, pitch, a 120 Hz mode; two actuators, two
// sensors) with the hood force and the POI moving: b_d and c_z bilinear in (x, y) over
// [−0.1, 0.1]² (scaling 0.1), as fit_position_model would store them.
PositionModel test_position_model() {
  const double m = 12.0, J = 0.4;
  PositionModelParts p;
  p.rigid_rank = 2;
  p.freq_hz = Vector::Constant(1, 120.0);
  p.damping = Vector::Constant(1, 0.01);
  p.Cy.resize(2, 3);
  p.Cy << 1, 0.28, 0.1, 1, -0.28, 0.1;
  p.Bu.resize(3, 2);
  p.Bu << 1 / m, 1 / m, 0.25 / J, -0.25 / J, 0.2, 0.2;
  p.Dyu = Matrix::Zero(2, 2);
  // Entries: c_z (3), D_zu (2), b_d (3), D_yd (2), D_zd.
  p.degree_x = 1;
  p.degree_y = 1;
  p.coefficients = Matrix::Zero(4, 11);
  p.coefficients.row(0) << 1, 0.05, -0.2, 1e-9, -2e-9, 1 / m, 0.05 / J, -0.25, 0, 0, 1e-8;
  p.coefficients.row(1) << 0, 0.1, 0.3, 0, 0, 0, 0.1 / J, 0.3, 0, 0, 0;  // x̃
  p.coefficients.row(2) << 0, 0, 0.2, 0, 0, 0, 0, 0.2, 1e-8, 0, 0;       // ỹ
  p.coefficients.row(3) << 0, 0, 0.05, 0, 0, 0, 0, 0.05, 0, 0, 0;        // x̃ỹ
  p.scaling = {0.0, 0.1, 0.0, 0.1};
  p.positions.resize(4, 2);
  p.positions << -0.1, -0.1, 0.1, -0.1, -0.1, 0.1, 0.1, 0.1;
  p.identified_parameters = Matrix::Zero(4, 11);
  p.shared_fit.sensor_noise_m = Vector::Constant(2, 1e-9);
  PositionModel pm = PositionModel::from_parts(p);
  for (Index k = 0; k < 4; ++k)
    p.identified_parameters.row(k) =
        pm.parameters_at(p.positions(k, 0), p.positions(k, 1)).transpose();
  return PositionModel::from_parts(p);
}

ScheduledObserverDesign test_schedule(const PositionModel& pm) {
  ObserverTuning t;
  t.r = 1e-18;
  return design_position_schedule(pm, 0.025, DisturbanceModel::integrator(1), t, 1e-4);
}

template <class F>
void expect_refused_naming(F&& f, const std::string& file, const std::string& what) {
  try {
    f();
    ADD_FAILURE() << "accepted " << file;
  } catch (const InvalidArgument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(file), std::string::npos) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << msg;
  }
}

TEST(PositionModelFile, JsonAndMatRoundTripAndRefusals) {
  const fs::path dir = test::scratch_dir("position_model_file");
  const PositionModel pm = test_position_model();
  for (const char* name : {"pm.json", "pm.mat"}) {
    save_position_model(dir / name, pm);
    const PositionModel b = load_position_model(dir / name);
    EXPECT_EQ(b.rigid_rank(), pm.rigid_rank()) << name;
    EXPECT_EQ(b.freq_hz(), pm.freq_hz()) << name;
    EXPECT_EQ(b.damping(), pm.damping()) << name;
    EXPECT_EQ(b.Cy(), pm.Cy()) << name;
    EXPECT_EQ(b.Bu(), pm.Bu()) << name;
    EXPECT_EQ(b.coefficients(), pm.coefficients()) << name;
    EXPECT_EQ(b.positions(), pm.positions()) << name;
    EXPECT_EQ(b.identified_parameters(), pm.identified_parameters()) << name;
    EXPECT_EQ(b.shared_fit().sensor_noise_m, pm.shared_fit().sensor_noise_m) << name;
    // The same model: the plant at a position between the identified ones.
    EXPECT_EQ(b.parameters_at(0.03, -0.07), pm.parameters_at(0.03, -0.07)) << name;
  }
  EXPECT_THROW(save_position_model(dir / "pm.txt", pm), InvalidArgument);
  EXPECT_FALSE(fs::exists(dir / "pm.txt"));
  // A size that does not fit the others, and another format, named with the file.
  {
    std::ifstream in(dir / "pm.json");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto edit = [&](const std::string& from, const std::string& to, const char* out) {
      std::string t = text;
      const size_t at = t.find(from);
      ASSERT_NE(at, std::string::npos) << from;
      t.replace(at, from.size(), to);
      std::ofstream(dir / out) << t;
    };
    edit("\"freq_hz\": [\n    120.0\n  ]", "\"freq_hz\": [120.0, 200.0]", "bad_freq.json");
    expect_refused_naming([&] { load_position_model(dir / "bad_freq.json"); }, "bad_freq.json",
                          "damping");
    edit("\"poise.position_model\"", "\"poise.model\"", "bad_format.json");
    expect_refused_naming([&] { load_position_model(dir / "bad_format.json"); }, "bad_format.json",
                          "format");
    edit("\"sx\": 0.1", "\"sx\": -0.1", "bad_scale.json");
    expect_refused_naming([&] { load_position_model(dir / "bad_scale.json"); }, "bad_scale.json",
                          "scaling");
  }
  PositionModelParts p = pm.parts();
  p.Cy = Matrix::Ones(2, 2);
  EXPECT_THROW(PositionModel::from_parts(p), InvalidArgument);
}

TEST(ScheduledObserverFile, JsonAndMatRoundTripAndRefusals) {
  const fs::path dir = test::scratch_dir("scheduled_observer_file");
  const PositionModel pm = test_position_model();
  const ScheduledObserverDesign s = test_schedule(pm);
  ASSERT_EQ(s.nx(), 9);
  ASSERT_EQ(s.ny_grid(), 9);
  const ObserverChannels ch = observer_channels(pm.plant_at(0, 0));
  for (const char* name : {"s.json", "s.mat"}) {
    save_scheduled_observer(dir / name, s, ch);
    EXPECT_TRUE(is_scheduled_observer_file(dir / name)) << name;
    const LoadedScheduledObserver b = load_scheduled_observer(dir / name);
    EXPECT_EQ(b.design.grid_x, s.grid_x) << name;
    EXPECT_EQ(b.design.grid_y, s.grid_y) << name;
    ASSERT_EQ(b.design.designs.size(), s.designs.size()) << name;
    for (size_t i = 0; i < s.designs.size(); i += 7) {
      EXPECT_EQ(b.design.designs[i].Ad, s.designs[i].Ad) << name << " design " << i;
      EXPECT_EQ(b.design.designs[i].M, s.designs[i].M) << name << " design " << i;
      EXPECT_EQ(b.design.designs[i].plant.Cz, s.designs[i].plant.Cz) << name << " design " << i;
      EXPECT_EQ(b.design.designs[i].tuning.r, s.designs[i].tuning.r) << name;
    }
    EXPECT_EQ(b.channels.u, ch.u) << name;
    EXPECT_EQ(b.channels.y, ch.y) << name;
    // The runtime on the loaded file gives the library's estimates bit for bit.
    const Index N = 300;
    const auto [u, y] = test::random_observer_inputs(N, 2, 2, 3);
    Matrix pos(N, 2);
    for (Index k = 0; k < N; ++k) pos.row(k) << -0.1 + 0.2 * k / double(N), 0.05;
    ScheduledObserverRuntime ra(s), rb(b.design);
    EXPECT_EQ(ra.run(u, y, pos), rb.run(u, y, pos)) << name;
  }
  EXPECT_FALSE(is_scheduled_observer_file(dir / "missing.json"));
  {
    std::ifstream in(dir / "s.json");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const size_t at = text.find("\"x_m\":[");
    ASSERT_NE(at, std::string::npos);
    std::string t = text;
    t.insert(at + 7, "-0.5,");  // one grid point more than designs, and uneven
    std::ofstream(dir / "bad_grid.json") << t;
    expect_refused_naming([&] { load_scheduled_observer(dir / "bad_grid.json"); }, "bad_grid.json",
                          "grid.x_m");
  }
  expect_refused_naming([&] { load_scheduled_observer(dir / "s.json.txt"); }, "s.json.txt", "");
}

// Compiles the scheduled observer's header with a driver that reads u(k), y(k) and the
// position per line, and compares its ẑ and d̂ with ScheduledObserverRuntime along a moving
// record that crosses the grid (hand-overs in both axes) and leaves it (the edge designs).
TEST(ScheduledObserverFile, CompiledHeaderMatchesTheLibraryAlongAMovingRecord) {
  const fs::path dir = test::scratch_dir("export_scheduled_c");
  const PositionModel pm = test_position_model();
  const ScheduledObserverDesign s = test_schedule(pm);
  write_scheduled_observer_c_header(s, dir / "sched.h", "sched");
  const Index N = 4000;
  const auto [u, y] = test::random_observer_inputs(N, 2, 2, 17);
  Matrix pos(N, 2);
  for (Index k = 0; k < N; ++k) {
    const double t = static_cast<double>(k) / static_cast<double>(N);
    pos.row(k) << 0.12 * std::sin(2 * M_PI * 1.5 * t), 0.11 * std::cos(2 * M_PI * 2.0 * t);
  }
  {
    std::ofstream in(dir / "in.txt");
    in.precision(17);
    for (Index k = 0; k < N; ++k)
      in << u(k, 0) << " " << u(k, 1) << " " << y(k, 0) << " " << y(k, 1) << " " << pos(k, 0) << " "
         << pos(k, 1) << "\n";
  }
  {
    std::ofstream c(dir / "driver.c");
    c << "#include <stdio.h>\n#include \"sched.h\"\n"
         "int main(void) {\n"
         "  sched_state s = {{0}, 0, 0};\n"
         "  double up[SCHED_NU] = {0}, u[SCHED_NU], y[SCHED_NY], z[SCHED_NZ], dh[SCHED_ND], px,"
         " py;\n"
         "  int i, first = 1;\n"
         "  for (;;) {\n"
         "    for (i = 0; i < SCHED_NU; ++i) if (scanf(\"%lf\", &u[i]) != 1) goto done;\n"
         "    for (i = 0; i < SCHED_NY; ++i) if (scanf(\"%lf\", &y[i]) != 1) return 1;\n"
         "    if (scanf(\"%lf %lf\", &px, &py) != 2) return 1;\n"
         "    if (first) { sched_reset(&s, px, py); first = 0; }\n"
         "    sched_step(&s, up, y, px, py, z, dh);\n"
         "    for (i = 0; i < SCHED_NZ; ++i) printf(\"%.17g \", z[i]);\n"
         "    for (i = 0; i < SCHED_ND; ++i) printf(\"%.17g \", dh[i]);\n"
         "    printf(\"\\n\");\n"
         "    for (i = 0; i < SCHED_NU; ++i) up[i] = u[i];\n"
         "  }\n"
         "done:\n"
         "  fprintf(stderr, \"%ld\\n\", s.switches);\n"
         "  return 0;\n"
         "}\n";
  }
  const std::string d_ = dir.string();
  const std::string build = "cc -std=c89 -pedantic -Wall -Wextra -Werror -O2 -o '" + d_ +
                            "/driver' '" + d_ + "/driver.c'";
  ASSERT_EQ(std::system(build.c_str()), 0) << build;
  const std::string run = "'" + d_ + "/driver' < '" + d_ + "/in.txt' > '" + d_ + "/out.txt' 2> '" +
                          d_ + "/switches.txt'";
  ASSERT_EQ(std::system(run.c_str()), 0) << run;
  ScheduledObserverRuntime rt(s);
  const Matrix ref = rt.run(u, y, pos);
  ASSERT_GT(rt.switches(), 20);  // the record crosses many cells
  long switches = -1;
  std::ifstream(dir / "switches.txt") >> switches;
  EXPECT_EQ(switches, rt.switches());
  std::ifstream out(dir / "out.txt");
  Matrix got(ref.rows(), ref.cols());
  for (Index i = 0; i < got.size(); ++i) {
    double v;
    ASSERT_TRUE(out >> v) << "C driver output ended at entry " << i;
    got(i / got.cols(), i % got.cols()) = v;
  }
  for (Index c = 0; c < ref.cols(); ++c) {
    const double scale = ref.col(c).cwiseAbs().maxCoeff();
    ASSERT_GT(scale, 0.0);
    EXPECT_LE((got.col(c) - ref.col(c)).cwiseAbs().maxCoeff(), 1e-12 * scale) << "column " << c;
  }
  EXPECT_THROW(scheduled_observer_c_header(s, "9x"), InvalidArgument);
}

}  // namespace
}  // namespace poise
