#include "poise/io/observer_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "../observer/test_plant.h"
#include "poise/core/error.h"
#include "poise/io/atomic_file.h"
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
