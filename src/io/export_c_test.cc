#include "poise/io/export_c.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "poise/core/error.h"
#include "../observer/test_plant.h"
#include "test_util.h"

namespace poise {
namespace {

namespace fs = std::filesystem;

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
  const std::string d_ = dir.string();
  const std::string build = "cc -std=c89 -pedantic -Wall -Wextra -Werror -O2 -o '" + d_ + "/driver' '" +
                            d_ + "/driver.c'";
  ASSERT_EQ(std::system(build.c_str()), 0) << build;
  const std::string run = "'" + d_ + "/driver' < '" + d_ + "/in.txt' > '" + d_ + "/out.txt'";
  ASSERT_EQ(std::system(run.c_str()), 0) << run;

  ObserverRuntime rt(d);
  const Matrix ref = rt.run(u, y);  // N × (nz + nd), u(k−1) at step k
  std::ifstream out(dir / "out.txt");
  Matrix got(N, d.nz() + d.nd());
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
}

TEST(ExportC, RefusesBadPrefixAndContinuousDesign) {
  const ObserverDesign d = test_observer_design();
  EXPECT_THROW(observer_c_header(d, "1abc"), InvalidArgument);
  EXPECT_THROW(observer_c_header(d, "a-b"), InvalidArgument);
  ObserverDesign c = d;
  c.ts = 0;
  EXPECT_THROW(observer_c_header(c), InvalidArgument);
  EXPECT_NE(observer_c_header(d, "stage_obs").find("static void stage_obs_step("), std::string::npos);
  EXPECT_NE(observer_c_header(d, "stage_obs").find("#define STAGE_OBS_N 7"), std::string::npos);
}

}  // namespace
}  // namespace poise
