#include "poise/io/observer_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "../observer/test_plant.h"
#include "poise/core/error.h"
#include "poise/io/atomic_file.h"
#include "poise/io/config.h"
#include "poise/io/controller_file.h"
#include "poise/io/excitation_file.h"
#include "poise/io/records.h"
#include "poise/io/report.h"
#include "poise/io/stage_config.h"
#include "test_util.h"

namespace poise {
namespace {

namespace fs = std::filesystem;

fs::path observer_file_dir() { return test::scratch_dir("observer_file"); }

ObserverChannels named_channels() {
  return {{{"fx", "u"}, {"fy", "u"}}, {{"s1", "y"}, {"s2", "y"}}, {{"poi", "z"}}, {{"hood", "d"}}};
}

// The loaded observer runs exactly like the designed one.
void expect_same_run(const ObserverDesign& a, const ObserverDesign& b) {
  const auto [u, y] = test::random_observer_inputs(200, a.nu(), a.ny(), 3);
  ObserverRuntime ra(a), rb(b);
  const Matrix ea = ra.run(u, y), eb = rb.run(u, y);
  ASSERT_EQ(ea.rows(), eb.rows());
  ASSERT_EQ(ea.cols(), eb.cols());
  EXPECT_EQ(ea, eb);  // the same doubles in, the same arithmetic
}

TEST(ObserverFile, JsonAndMatRoundTripRunIdentically) {
  const ObserverDesign d = test_observer_design();
  for (const char* name : {"obs.json", "obs.mat"}) {
    const fs::path p = observer_file_dir() / name;
    save_observer(p, d, named_channels());
    const LoadedObserver o = load_observer(p);
    SCOPED_TRACE(name);
    EXPECT_TRUE(o.design.ok());
    EXPECT_EQ(o.design.ts, d.ts);
    EXPECT_EQ(o.design.num_states(), d.num_states());
    EXPECT_EQ(o.design.M, d.M);
    EXPECT_EQ(o.design.plant.Dzu, d.plant.Dzu);
    EXPECT_DOUBLE_EQ(o.design.tuning.r, d.tuning.r);
    EXPECT_EQ(o.design.disturbance.kind, d.disturbance.kind);
    ASSERT_EQ(o.channels.u.size(), 2u);
    EXPECT_EQ(o.channels.u[1].name, "fy");
    EXPECT_EQ(o.channels.y[0].name, "s1");
    EXPECT_EQ(o.channels.z[0].name, "poi");
    EXPECT_EQ(o.channels.d[0].name, "hood");
    expect_same_run(d, o.design);
  }
}

TEST(ObserverFile, RefusesWrongSizesAndFormatsByName) {
  const ObserverDesign d = test_observer_design();
  const fs::path good = observer_file_dir() / "good.json";
  save_observer(good, d, named_channels());
  std::string text = read_file(good);
  // Drop the first row of M: the loader names the variable and the expected shape.
  nlohmann::json j = nlohmann::json::parse(text);
  j["M"].erase(0);
  const fs::path bad = observer_file_dir() / "bad_M.json";
  write_file_atomic(bad, j.dump());
  try {
    load_observer(bad);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("bad_M.json"), std::string::npos) << w;
    EXPECT_NE(w.find("'M'"), std::string::npos) << w;
  }
  j = nlohmann::json::parse(text);
  j["format"] = "poise.model";
  write_file_atomic(bad, j.dump());
  EXPECT_THROW(load_observer(bad), InvalidArgument);
  j = nlohmann::json::parse(text);
  j["Ts"] = 0.0;
  write_file_atomic(bad, j.dump());
  EXPECT_THROW(load_observer(bad), InvalidArgument);
  EXPECT_THROW(load_observer(observer_file_dir() / "missing.json"), InvalidArgument);
  EXPECT_THROW(save_observer(observer_file_dir() / "obs.txt", d, named_channels()),
               InvalidArgument);
  // A continuous-only design cannot be saved as a runnable observer.
  ObserverDesign c = d;
  c.ts = 0;
  EXPECT_THROW(save_observer(observer_file_dir() / "c.json", c, named_channels()), InvalidArgument);
  // Channel names that do not fit the design.
  ObserverChannels wrong = named_channels();
  wrong.y.pop_back();
  EXPECT_THROW(save_observer(observer_file_dir() / "w.json", d, wrong), InvalidArgument);
}

TEST(ObserverFile, MatHoldsTheEstimatorForMatlab) {
  // A, B, C, D of the saved estimator equal discrete_observer_system (what ss(A,B,C,D,Ts) is).
  const ObserverDesign d = test_observer_design();
  const fs::path p = observer_file_dir() / "ss.json";
  save_observer_json(p, d, named_channels());
  const nlohmann::json j = nlohmann::json::parse(read_file(p));
  const StateSpace sys = discrete_observer_system(d);
  ASSERT_EQ(j["estimator"]["A"].size(), static_cast<size_t>(sys.A().rows()));
  EXPECT_DOUBLE_EQ(j["estimator"]["B"][0][0].get<double>(), sys.B()(0, 0));
  EXPECT_DOUBLE_EQ(j["estimator"]["D"][0][1].get<double>(), sys.D()(0, 1));
  EXPECT_DOUBLE_EQ(j["Ts"].get<double>(), 1e-4);
}

TEST(ObserverFile, DisturbanceModelSpecs) {
  EXPECT_EQ(disturbance_model_from_spec("integrator", 1).num_states(), 1);
  EXPECT_EQ(disturbance_model_from_spec("double-integrator", 2).num_states(), 4);
  EXPECT_EQ(disturbance_model_from_spec("resonator:140", 1).num_states(), 2);
  EXPECT_EQ(disturbance_model_from_spec("resonator:140:0.05", 1).num_states(), 2);
  EXPECT_EQ(disturbance_model_from_spec("low-pass:20", 1).num_states(), 1);
  for (const char* bad : {"", "integrator:3", "resonator", "resonator:-1", "resonator:x",
                          "low-pass:20:1", "spline"}) {
    try {
      disturbance_model_from_spec(bad, 1);
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("'") + bad + "'"), std::string::npos)
          << e.what();
    }
  }
}

}  // namespace
}  // namespace poise

namespace poise {
namespace {

// Every reader refuses a directory, a missing file and a path through a file by
// InvalidArgument naming the path and what is wrong (require_readable_file), whatever the
// extension says; the CLI turns that into exit code 2 (tests/cli/paths_test.py).
TEST(Readers, DirectoriesAndMissingFilesAreRefusedNamingThePath) {
  const std::filesystem::path dir = test::scratch_dir("readers");
  const std::vector<std::pair<std::string, std::function<void(const std::string&)>>> readers = {
      {"rec.mat", [](const std::string& p) { read_time_record(p); }},
      {"rec.csv", [](const std::string& p) { read_time_record(p); }},
      {"records", [](const std::string& p) { read_time_record(p); }},
      {"frf.json", [](const std::string& p) { load_frf(p); }},
      {"frf.mat", [](const std::string& p) { load_frf(p); }},
      {"model.json", [](const std::string& p) { load_model(p); }},
      {"model.mat", [](const std::string& p) { load_model(p); }},
      {"observer.json", [](const std::string& p) { load_observer(p); }},
      {"observer.mat", [](const std::string& p) { load_observer(p); }},
      {"controller.json", [](const std::string& p) { load_controller(p); }},
      {"excitation.json", [](const std::string& p) { load_excitation_json(p); }},
      {"poise.toml", [](const std::string& p) { config_from_file(p); }},
      {"scan.toml", [](const std::string& p) { scan_config_from_file(p); }},
      {"stage.toml", [](const std::string& p) { stage_config_from_file(p); }},
      {"data.json", [](const std::string& p) { read_report_data(p); }},
  };
  std::ofstream(dir / "plain") << "x\n";
  for (const auto& [name, read] : readers) {
    const std::string d = (dir / name).string();
    std::filesystem::create_directories(d);
    const std::string m = test::invalid_argument_message([&] { read(d); }, "(accepted)");
    EXPECT_NE(m.find(d + ": is a directory"), std::string::npos) << name << ": " << m;
    const std::string missing = (dir / ("missing-" + name)).string();
    const std::string mm = test::invalid_argument_message([&] { read(missing); }, "(accepted)");
    EXPECT_NE(mm.find(missing + ": no such file"), std::string::npos) << name << ": " << mm;
    const std::string through = (dir / "plain" / name).string();
    const std::string mt = test::invalid_argument_message([&] { read(through); }, "(accepted)");
    EXPECT_NE(mt.find(through + ": no such file"), std::string::npos) << name << ": " << mt;
  }
}

}  // namespace
}  // namespace poise
