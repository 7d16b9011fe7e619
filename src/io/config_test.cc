#include "poise/io/config.h"

#include <gtest/gtest.h>

#include "poise/core/error.h"
#include "poise/io/stage_config.h"
#include "test_util.h"

namespace poise {
namespace {

std::string error_of(const std::string& toml) {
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
    const std::string line = text.substr(pos + 1, end == std::string::npos ? std::string::npos : end - pos - 1);
    pos += 1;
    if (line.empty() || line[0] == '#' || line[0] == '[') continue;
    ++keys;
    EXPECT_NE(line.find('#'), std::string::npos) << "no comment: " << line;
  }
  EXPECT_GT(keys, 30u);
}

TEST(Config, UnknownAndBadKeysAreNamed) {
  EXPECT_NE(error_of("[observer]\nrr = 1\n").find("unknown key observer.rr"), std::string::npos);
  EXPECT_NE(error_of("[identifcation]\nperiods = 3\n").find("unknown section [identifcation]"), std::string::npos);
  EXPECT_NE(error_of("[identification]\nperiods = \"ten\"\n").find("identification.periods"), std::string::npos);
  EXPECT_NE(error_of("[identification]\nperiods = 1\n").find("identification.periods"), std::string::npos);
  EXPECT_NE(error_of("[plate]\nthickness_m = -0.01\n").find("thickness"), std::string::npos);
  EXPECT_NE(error_of("[time_domain]\nrun_s = 0.1\n").find("time_domain"), std::string::npos);
  EXPECT_NE(error_of("[observer\n").find("poise.toml:1"), std::string::npos);
}

TEST(Config, AStageOnlyFileIsAConfiguration) {
  const std::string stage_only = stage_config_to_toml(default_stage_config());
  const DemoOptions o = config_from_toml(stage_only);
  EXPECT_EQ(o.periods, DemoOptions{}.periods);
  EXPECT_DOUBLE_EQ(o.stage.fs_hz, default_stage_config().fs_hz);
}

}  // namespace
}  // namespace poise
