#include "poise/io/config.h"

#include <gtest/gtest.h>

#include "poise/core/error.h"
#include "poise/io/stage_config.h"
#include "test_util.h"

namespace poise {
namespace {

std::string config_error_of(const std::string& toml) {
  return test::invalid_argument_message([&] { config_from_toml(toml, "poise.toml"); });
}

TEST(Config, DefaultsRoundTripThroughTheirOwnText) {
  DemoOptions o;
  o.periods = 6;
  o.r_min = 3e-25;
  o.window_s = 0.02;
  o.stage.thickness_m = 0.031;
  o.seed = 7;
  const DemoOptions back = config_from_toml(config_to_toml(o));
  EXPECT_EQ(back.periods, 6);
  EXPECT_DOUBLE_EQ(back.r_min, 3e-25);
  EXPECT_DOUBLE_EQ(back.window_s, 0.02);
  EXPECT_DOUBLE_EQ(back.stage.thickness_m, 0.031);
  EXPECT_EQ(back.seed, 7u);
  EXPECT_EQ(config_to_toml(back), config_to_toml(o));
}

TEST(Config, EveryKeyIsCommented) {
  const std::string text = config_to_toml(DemoOptions{});
  size_t pos = 0, keys = 0;
  while ((pos = text.find('\n', pos)) != std::string::npos) {
    const size_t end = text.find('\n', pos + 1);
    const std::string line =
        text.substr(pos + 1, end == std::string::npos ? std::string::npos : end - pos - 1);
    pos += 1;
    if (line.empty() || line[0] == '#' || line[0] == '[') continue;
    ++keys;
    EXPECT_NE(line.find('#'), std::string::npos) << "no comment: " << line;
  }
  EXPECT_GT(keys, 30u);
}

TEST(Config, UnknownAndBadKeysAreNamed) {
  EXPECT_NE(config_error_of("[observer]\nrr = 1\n").find("unknown key observer.rr"),
            std::string::npos);
  EXPECT_NE(
      config_error_of("[identifcation]\nperiods = 3\n").find("unknown section [identifcation]"),
      std::string::npos);
  EXPECT_NE(config_error_of("[identification]\nperiods = \"ten\"\n").find("identification.periods"),
            std::string::npos);
  EXPECT_NE(config_error_of("[identification]\nperiods = 1\n").find("identification.periods"),
            std::string::npos);
  EXPECT_NE(config_error_of("[plate]\nthickness_m = -0.01\n").find("thickness"), std::string::npos);
  EXPECT_NE(config_error_of("[time_domain]\nrun_s = 0.1\n").find("time_domain"), std::string::npos);
  EXPECT_NE(config_error_of("[observer\n").find("poise.toml:1"), std::string::npos);
}

TEST(Config, TheScanSectionIsReadAndCheckedByKey) {
  const ScanOptions o = scan_config_from_toml(
      "[scan]\nlines = 5\nspeed_m_s = 0.5\ngrid_x = 4\nschedule_spacing_m = 0.02\n"
      "x_min_m = -0.1\n[identification]\nperiods = 3\n");
  EXPECT_EQ(o.path.lines, 5);
  EXPECT_DOUBLE_EQ(o.path.speed_m_s, 0.5);
  EXPECT_DOUBLE_EQ(o.path.x_min_m, -0.1);
  EXPECT_EQ(o.grid_x, 4);
  EXPECT_EQ(o.grid_y, 3);
  EXPECT_DOUBLE_EQ(o.schedule_spacing_m, 0.02);
  EXPECT_EQ(o.base.periods, 3);  // the other sections as for the demo
  // The default file, [scan] included, is a scan configuration and a demo configuration.
  const ScanOptions d = scan_config_from_toml(config_to_toml(DemoOptions{}));
  EXPECT_EQ(d.path, ScanSpec{});
  EXPECT_EQ(d.grid_x, ScanOptions{}.grid_x);
  const auto scan_error = [](const std::string& t) {
    return test::invalid_argument_message([&] { scan_config_from_toml(t, "poise.toml"); });
  };
  EXPECT_NE(scan_error("[scan]\nlines = 0\n").find("scan.lines"), std::string::npos);
  EXPECT_NE(scan_error("[scan]\nspeed = 1\n").find("unknown key scan.speed"), std::string::npos);
  EXPECT_NE(scan_error("[scan]\ngrid_x = 12\n").find("scan.grid_x"), std::string::npos);
  EXPECT_NE(scan_error("[scan]\nschedule_spacing_m = -1\n").find("scan.schedule_spacing_m"),
            std::string::npos);
  EXPECT_NE(scan_error("[scan]\nspeed_m_s = \"fast\"\n").find("scan.speed_m_s"), std::string::npos);
  // A demo configuration refuses a bad [scan] too: one file serves both commands.
  EXPECT_NE(config_error_of("[scan]\nlines = -2\n").find("scan.lines"), std::string::npos);
}

TEST(Config, AStageOnlyFileIsAConfiguration) {
  const std::string stage_only = stage_config_to_toml(default_stage_config());
  const DemoOptions o = config_from_toml(stage_only);
  EXPECT_EQ(o.periods, DemoOptions{}.periods);
  EXPECT_DOUBLE_EQ(o.stage.fs_hz, default_stage_config().fs_hz);
}

}  // namespace
}  // namespace poise
