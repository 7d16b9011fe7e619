// The stage configuration file: round trip, defaults for missing keys, refusal by name.
#include "poise/io/stage_config.h"

#include <gtest/gtest.h>

#include "poise/core/error.h"
#include "test_util.h"

namespace poise {
namespace {

std::string stage_config_error_of(const std::string& text) {
  return test::invalid_argument_message([&] { stage_config_from_toml(text, "stage.toml"); },
                                        "no error");
}

TEST(StageConfigToml, RoundTripOfTheDefaultAndAModifiedConfig) {
  const StageConfig def = default_stage_config();
  EXPECT_EQ(stage_config_from_toml(stage_config_to_toml(def)), def);
  StageConfig c = def;
  c.thickness_m = 0.05;
  c.youngs_modulus_pa = 1.234567890123e9;
  c.elements_x = 12;
  c.damping_per_mode = {0.02, 0.005};
  c.sensors.push_back({0.1, -0.3});
  c.poi = {-0.1, 0.2};
  c.computational_delay = true;
  c.fs_hz = 8000.0;
  const std::string text = stage_config_to_toml(c);
  EXPECT_NE(text.find("# thickness h (m)"), std::string::npos);
  EXPECT_EQ(stage_config_from_toml(text), c);
}

TEST(StageConfigToml, MissingKeysTakeDefaults) {
  const StageConfig c =
      stage_config_from_toml("[plate]\nthickness_m = 0.05\n[mesh]\nelements_x = 10\n");
  StageConfig expected = default_stage_config();
  expected.thickness_m = 0.05;
  expected.elements_x = 10;
  EXPECT_EQ(c, expected);
  EXPECT_EQ(stage_config_from_toml(""), default_stage_config());
  // Integers are accepted where a number is expected.
  EXPECT_DOUBLE_EQ(stage_config_from_toml("[control]\nfs_hz = 5000\n").fs_hz, 5000.0);
}

TEST(StageConfigToml, RefusesBadInputByName) {
  EXPECT_EQ(stage_config_error_of("[plate]\nthicknes = 0.06\n"),
            "stage.toml: unknown key plate.thicknes");
  EXPECT_EQ(stage_config_error_of("[plates]\nthickness_m = 0.06\n"),
            "stage.toml: unknown section [plates]");
  EXPECT_EQ(stage_config_error_of("[plate]\nthickness_m = -0.01\n"),
            "stage.toml: plate.thickness_m: expected > 0, got -0.01");
  EXPECT_EQ(stage_config_error_of("[plate]\nthickness_m = \"thick\"\n"),
            "stage.toml: plate.thickness_m: expected a number, got string");
  EXPECT_EQ(stage_config_error_of("[mesh]\nelements_x = 2.5\n"),
            "stage.toml: mesh.elements_x: expected an integer, got float");
  EXPECT_EQ(
      stage_config_error_of("[geometry]\nsensors = [[0.28, 0.15], [-0.15, 0.28], [0.4, 0.0]]\n"),
      "stage.toml: geometry.sensors[2]: (0.4, 0) is off the 0.6×0.6 m plate");
  EXPECT_EQ(stage_config_error_of("[geometry]\nsensors = [[0.28, 0.15], [-0.15, 0.28]]\n"),
            "stage.toml: geometry.sensors: expected at least 3, got 2");
  EXPECT_EQ(stage_config_error_of("[geometry]\npoi = [0.1]\n"),
            "stage.toml: geometry.poi: expected [x_m, y_m], got array");
  EXPECT_NE(stage_config_error_of("[plate\n").find("stage.toml:1:"), std::string::npos);
  EXPECT_EQ(stage_config_error_of("thickness_m = 0.06\n"), "stage.toml: unknown key thickness_m");
}

}  // namespace
}  // namespace poise
