#include "poise/io/export_c.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>

#include "../observer/test_plant.h"
#include "poise/control/inferential.h"
#include "poise/control/inferential_design.h"
#include "poise/core/error.h"
#include "poise/core/simulate.h"
#include "poise/io/controller_file.h"
#include "poise/stage/stage.h"
#include "test_util.h"

namespace poise {
namespace {

namespace fs = std::filesystem;

// Compiles DIR/driver.c (C89, warnings as errors), runs it on DIR/in.txt and compares its
// whitespace-separated output, row by row, with @p ref column by column to @p rel_tol of each
// column's largest magnitude.
void compile_run_and_compare(const fs::path& dir, const Matrix& ref, double rel_tol) {
  const std::string d_ = dir.string();
  const std::string build = "cc -std=c89 -pedantic -Wall -Wextra -Werror -O2 -o '" + d_ +
                            "/driver' '" + d_ + "/driver.c'";
  ASSERT_EQ(std::system(build.c_str()), 0) << build;
  const std::string run = "'" + d_ + "/driver' < '" + d_ + "/in.txt' > '" + d_ + "/out.txt'";
  ASSERT_EQ(std::system(run.c_str()), 0) << run;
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
    EXPECT_LE((got.col(c) - ref.col(c)).cwiseAbs().maxCoeff(), rel_tol * scale) << "column " << c;
  }
}

TEST(ExportC, CompiledHeaderMatchesTheRuntimeSampleBySample) {
  const fs::path dir = test::scratch_dir("export_c");
  const ObserverDesign d = test_observer_design();
  write_observer_c_header(d, dir / "observer.h");

  const Index N = 500;
  const auto [u, y] = test::random_observer_inputs(N, d.nu(), d.ny(), 11);
  {
    std::ofstream in(dir / "in.txt");
    in.precision(17);
    for (Index k = 0; k < N; ++k) {
      for (Index j = 0; j < d.nu(); ++j) in << u(k, j) << " ";
      for (Index j = 0; j < d.ny(); ++j) in << y(k, j) << " ";
      in << "\n";
    }
  }
  {
    std::ofstream c(dir / "driver.c");
    c << "#include <stdio.h>\n#include \"observer.h\"\n"
         "int main(void) {\n"
         "  double x[POISE_OBSERVER_N] = {0}, up[POISE_OBSERVER_NU] = {0}, u[POISE_OBSERVER_NU],\n"
         "         y[POISE_OBSERVER_NY], z[POISE_OBSERVER_NZ], dh[POISE_OBSERVER_ND + 1];\n"
         "  int i;\n"
         "  for (;;) {\n"
         "    for (i = 0; i < POISE_OBSERVER_NU; ++i) if (scanf(\"%lf\", &u[i]) != 1) return 0;\n"
         "    for (i = 0; i < POISE_OBSERVER_NY; ++i) if (scanf(\"%lf\", &y[i]) != 1) return 1;\n"
         "    poise_observer_step(x, up, y, z, dh);\n"
         "    for (i = 0; i < POISE_OBSERVER_NZ; ++i) printf(\"%.17g \", z[i]);\n"
         "    for (i = 0; i < POISE_OBSERVER_ND; ++i) printf(\"%.17g \", dh[i]);\n"
         "    printf(\"\\n\");\n"
         "    for (i = 0; i < POISE_OBSERVER_NU; ++i) up[i] = u[i];\n"
         "  }\n"
         "}\n";
  }
  ObserverRuntime rt(d);
  compile_run_and_compare(dir, rt.run(u, y), 1e-12);  // N × (nz + nd), u(k−1) at step k
}

TEST(ExportC, RefusesBadPrefixAndContinuousDesign) {
  const ObserverDesign d = test_observer_design();
  EXPECT_THROW(observer_c_header(d, "1abc"), InvalidArgument);
  EXPECT_THROW(observer_c_header(d, "a-b"), InvalidArgument);
  ObserverDesign c = d;
  c.ts = 0;
  EXPECT_THROW(observer_c_header(c), InvalidArgument);
  EXPECT_NE(observer_c_header(d, "stage_obs").find("static void stage_obs_step("),
            std::string::npos);
  EXPECT_NE(observer_c_header(d, "stage_obs").find("#define STAGE_OBS_N 7"), std::string::npos);
}

// The inferential controller of the default stage with an observer on its first flexible mode,
// blended, with the d̂ compensation and the acceleration feedforward (input a_ref), so that
// every block of K is exercised; @p designed: with the rigid-body controllers designed for the
// loop (design_inferential_loop) and the compensation's gain sized (design_compensation), as
// `poise export --inferential --design --compensate-hz 30 --feedforward` writes it.
struct StageController {
  StateSpace k;
  std::optional<InferentialDesign> design;
};

StageController build_stage_controller(bool designed) {
  const Stage stage(default_stage_config());
  const DofFeedback base = DofFeedback::from_stage(stage);
  ObserverTuning t;
  t.r = 1e-21;
  const ObserverDesign o =
      observer(stage.standard_plant(1), DisturbanceModel::integrator(1), t, base.ts);
  InferentialOptions opt{.blend_hz = 20.0, .compensate_disturbance = true, .compensation_hz = 50.0};
  StageController out;
  DofFeedback fb = base;
  if (designed) {
    out.design =
        design_inferential_loop(base,
                                {stage.dof_controller_shape(0), stage.dof_controller_shape(1),
                                 stage.dof_controller_shape(2)},
                                o, {.blend_hz = 20.0});
    fb = out.design->feedback;
    InferentialDesignSpec spec;
    spec.compensation_hz = {30.0};
    const CompensationDesign c = design_compensation(fb, base, o, {.blend_hz = 20.0}, spec);
    opt = c.options;
    opt.compensate_disturbance = true;  // every block, even where the sizing found α = 0
  }
  opt.acceleration_feedforward = acceleration_feedforward_gain(fb, o);
  out.k = inferential_controller_u(fb, &o, opt);
  return out;
}

// Each built once (the design takes about a second).
const StageController& stage_inferential_controller(bool designed = false) {
  static const StageController plain = build_stage_controller(false);
  static const StageController with_design = build_stage_controller(true);
  return designed ? with_design : plain;
}

class CompiledController : public ::testing::TestWithParam<bool> {};

TEST_P(CompiledController, MatchesTheLibrarysLoopSampleBySample) {
  const fs::path dir =
      test::scratch_dir(GetParam() ? "export_designed_controller" : "export_controller");
  const StateSpace k = stage_inferential_controller(GetParam()).k;
  write_controller_c_header(k, dir / "controller.h");
  const Index N = 2000, ni = k.num_inputs();
  ASSERT_EQ(k.input_indices("a").size(), 1u);
  ASSERT_EQ(k.input_indices("a")[0], ni - 1);
  ASSERT_EQ(k.input_indices("r")[0], ni - 2);
  EXPECT_NE(controller_c_header(k, "c").find("r_z, a_ref]"), std::string::npos);
  // a_ref reaches u: its columns of B and D are not zero.
  EXPECT_GT(k.B().col(ni - 1).norm() + k.D().col(ni - 1).norm(), 0.0);
  // Sensor readings of a few nm to µm, a setpoint ramp and a setpoint acceleration of a few
  // 0.1 m/s², as the loop sees them.
  Matrix in(N, ni);
  std::mt19937_64 gen(5);
  std::normal_distribution<double> normal(0.0, 1e-7);
  for (Index i = 0; i < N; ++i) {
    for (Index j = 0; j + 2 < ni; ++j) in(i, j) = normal(gen) + 1e-6 * std::sin(0.01 * i + j);
    in(i, ni - 2) = 1e-9 * i;
    in(i, ni - 1) = 0.3 * std::sin(0.003 * i);
  }
  {
    std::ofstream f(dir / "in.txt");
    f.precision(17);
    for (Index i = 0; i < N; ++i) {
      for (Index j = 0; j < ni; ++j) f << in(i, j) << " ";
      f << "\n";
    }
  }
  {
    std::ofstream c(dir / "driver.c");
    c << "#include <stdio.h>\n#include \"controller.h\"\n"
         "int main(void) {\n"
         "  double x[POISE_CONTROLLER_N] = {0}, in[POISE_CONTROLLER_NIN], "
         "out[POISE_CONTROLLER_NOUT];\n"
         "  int i;\n"
         "  for (;;) {\n"
         "    for (i = 0; i < POISE_CONTROLLER_NIN; ++i) if (scanf(\"%lf\", &in[i]) != 1) return "
         "0;\n"
         "    poise_controller_step(x, in, out);\n"
         "    for (i = 0; i < POISE_CONTROLLER_NOUT; ++i) printf(\"%.17g \", out[i]);\n"
         "    printf(\"\\n\");\n"
         "  }\n"
         "}\n";
  }
  compile_run_and_compare(dir, lsim(k, in), 1e-10);
}

// The conventional controllers and the designed ones (docs/method.md §8).
INSTANTIATE_TEST_SUITE_P(Design, CompiledController, ::testing::Values(false, true));

TEST(ControllerFile, JsonAndMatRoundTripAndRefusals) {
  const fs::path dir = test::scratch_dir("controller_file");
  const StageController& sc = stage_inferential_controller(true);
  const StateSpace& k = sc.k;
  ControllerInfo info;
  info.observer = "observer.json";
  info.design = sc.design;
  for (const char* name : {"k.json", "k.mat"}) {
    save_controller(dir / name, k, info);
    const StateSpace back = load_controller(dir / name);
    EXPECT_EQ(back.A(), k.A()) << name;
    EXPECT_EQ(back.B(), k.B()) << name;
    EXPECT_EQ(back.C(), k.C()) << name;
    EXPECT_EQ(back.D(), k.D()) << name;
    EXPECT_EQ(back.ts(), k.ts()) << name;
    EXPECT_EQ(back.inputs(), k.inputs()) << name;
    EXPECT_EQ(back.outputs(), k.outputs()) << name;
  }
  // The design's shapes are recorded beside the matrices.
  {
    std::ifstream f(dir / "k.json");
    const nlohmann::json j = nlohmann::json::parse(f);
    const auto& shapes = j.at("info").at("design").at("shapes");
    ASSERT_EQ(shapes.size(), 3u);
    EXPECT_EQ(shapes[0].at("bandwidth_hz").get<double>(), sc.design->shapes[0].bandwidth_hz);
    EXPECT_EQ(shapes[1].at("notch_hz").get<double>(), sc.design->shapes[1].notch_hz);
  }
  EXPECT_THROW(save_controller(dir / "k.txt", k, info), InvalidArgument);
  EXPECT_FALSE(fs::exists(dir / "k.txt"));
  EXPECT_THROW(save_controller(dir / "c.json", StateSpace::gain(Matrix::Ones(1, 1)), info),
               InvalidArgument);
  {
    std::ofstream f(dir / "bad.json");
    f << "{\"format\": \"poise.controller\", \"A\": [[1]]}";
  }
  try {
    load_controller(dir / "bad.json");
    FAIL() << "expected a refusal";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace poise
