#include "poise/io/report.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "poise/core/error.h"
#include "poise/io/atomic_file.h"
#include "test_util.h"

namespace poise {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

fs::path report_dir() { return test::scratch_dir("report"); }

// A 2-output, 1-input FRF on 3 lines with a P1 model on 4 frequencies.
json small_data() {
  json d;
  d["title"] = "small </script><!-- test";
  d["frf"] = {{"freq_hz", {1.0, 2.0, 3.0}},
              {"inputs", {"u1"}},
              {"outputs", {"y1", "z1"}},
              {"re", {{{1.0, 2.0, 3.0}}, {{4.0, 5.0, 6.0}}}},
              {"im", {{{0.0, 0.0, 0.0}}, {{0.0, 0.0, 0.5}}}},
              {"bound", {{{0.1, 0.1, 0.1}}, {{0.1, 0.1, 0.1}}}},
              {"periods", 4}};
  d["models"] = {{"freq_hz", {1.0, 2.0, 3.0, 4.0}},
                 {"P1",
                  {{"re", {{{1.0, 2.0, 3.0, 4.0}}, {{1.0, 2.0, 3.0, 4.0}}}},
                   {"im", {{{0.0, 0.0, 0.0, 0.0}}, {{0.0, 0.0, 0.0, 0.0}}}},
                   {"states", 2}}}};
  d["settings"] = {{"observer", {{"r", 1e-22}}}};
  return d;
}

TEST(Report, PageIsSelfContainedAndEmbedsTheData) {
  const std::string page = render_report(small_data());
  // plotly.js and the renderer are inlined, the data marker replaced.
  EXPECT_NE(page.find("plotly.js (basic - minified)"), std::string::npos);
  EXPECT_NE(page.find("poise-status"), std::string::npos);
  EXPECT_EQ(page.find("@POISE_DATA@"), std::string::npos);
  EXPECT_EQ(page.find("<script src="), std::string::npos);
  EXPECT_EQ(page.find("<link "), std::string::npos);
  // Strings cannot break out of the data element: every '<' in the JSON is escaped.
  EXPECT_EQ(page.find("small </script>"), std::string::npos);
  EXPECT_NE(page.find("small \\u003c/script>\\u003c!-- test"), std::string::npos);
  // The embedded JSON parses back to the same data.
  const std::string open = "<script id=\"poise-data\" type=\"application/json\">";
  const std::size_t a = page.find(open) + open.size();
  const std::size_t b = page.find("</script>", a);
  ASSERT_NE(b, std::string::npos);
  EXPECT_EQ(json::parse(page.substr(a, b - a)), small_data());
}

TEST(Report, WriteIsAtomicAndReadRoundTrips) {
  const fs::path dir = report_dir();
  const fs::path data_path = dir / "data.json";
  write_file_atomic(data_path, small_data().dump());
  const json back = read_report_data(data_path);
  EXPECT_EQ(back, small_data());
  const fs::path out = dir / "report.html";
  write_report(back, out);
  EXPECT_GT(fs::file_size(out), 1000000u);  // plotly.js alone is over 1 MB

  // Invalid data: the old report stays as it was and no temporary file is left behind.
  const auto size_before = fs::file_size(out);
  json bad = small_data();
  bad["frf"]["re"][1][0].erase(2);
  EXPECT_THROW(write_report(bad, out), InvalidArgument);
  EXPECT_EQ(fs::file_size(out), size_before);
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_TRUE(e.path() == out || e.path() == data_path) << e.path();
}

TEST(Report, BadDataNamesTheKey) {
  auto message = [](const json& d) {
    try {
      validate_report_data(d);
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(json::array()).find("expected a JSON object"), std::string::npos);
  json d = small_data();
  d["title"] = 3;
  EXPECT_NE(message(d).find("title: expected a string"), std::string::npos);
  d = small_data();
  d["frf"]["re"][1][0].erase(2);
  EXPECT_EQ(message(d), "frf.re[1][0]: expected 3 numbers, got 2");
  d = small_data();
  d["frf"]["im"][0][0][1] = "x";
  EXPECT_EQ(message(d), "frf.im[0][0][1]: expected a number, got string");
  d = small_data();
  d["models"]["P1"].erase("im");
  EXPECT_EQ(message(d), "models.P1.im: missing");
  d = small_data();
  d["metrics"] = 5;
  EXPECT_NE(message(d).find("metrics: expected an object"), std::string::npos);
  // Absent sections are fine.
  EXPECT_EQ(message(json{{"title", "empty"}}), "no error");
}

TEST(Report, ReadNamesTheFile) {
  const fs::path dir = report_dir();
  const fs::path p = dir / "broken.json";
  {
    std::ofstream f(p);
    f << "{\"title\": ";
  }
  try {
    read_report_data(p);
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find(p.string() + ": not valid JSON"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(read_report_data(dir / "absent.json"), InvalidArgument);
  fs::remove(p);
}

}  // namespace
}  // namespace poise
