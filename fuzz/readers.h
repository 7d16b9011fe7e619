// The readers of outside data, one per fuzz target (fuzz_<name>), shared by the libFuzzer
// harness (fuzz_reader.cc) and the regression test that replays the corpus and every input a
// fuzzer found (src/io/fuzz_regression_test.cc).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "poise/io/config.h"
#include "poise/io/excitation_file.h"
#include "poise/io/observer_file.h"
#include "poise/io/position_model_file.h"
#include "poise/io/records.h"
#include "poise/io/uff.h"

namespace poise::fuzz {

struct Reader {
  const char* name;       ///< the target is fuzz_<name>; its inputs live in fuzz/corpus/<name>
  const char* extension;  ///< the file name's extension the reader dispatches on
  void (*read)(const std::filesystem::path& path);
};

inline const std::vector<Reader>& readers() {
  static const std::vector<Reader> all = {
      {"mat_record", ".mat", [](const std::filesystem::path& p) { read_time_record_mat(p); }},
      {"csv_record", ".csv", [](const std::filesystem::path& p) { read_time_record_csv(p); }},
      {"config", ".toml", [](const std::filesystem::path& p) { config_from_file(p.string()); }},
      {"model_json", ".json",
       [](const std::filesystem::path& p) {
         load_model_json(p);
         load_model_sensor_noise(p);
       }},
      {"model_mat", ".mat",
       [](const std::filesystem::path& p) {
         load_model_mat(p);
         load_model_sensor_noise(p);
       }},
      {"frf_json", ".json", [](const std::filesystem::path& p) { load_frf_json(p); }},
      {"frf_mat", ".mat", [](const std::filesystem::path& p) { load_frf_mat(p); }},
      {"frf_uff", ".uff", [](const std::filesystem::path& p) { load_frf_uff(p); }},
      {"observer_json", ".json", [](const std::filesystem::path& p) { load_observer(p); }},
      {"observer_mat", ".mat", [](const std::filesystem::path& p) { load_observer(p); }},
      {"excitation_json", ".json", [](const std::filesystem::path& p) { load_excitation_json(p); }},
      {"position_model_json", ".json",
       [](const std::filesystem::path& p) { load_position_model(p); }},
      {"position_model_mat", ".mat",
       [](const std::filesystem::path& p) { load_position_model(p); }},
      {"scheduled_observer_json", ".json",
       [](const std::filesystem::path& p) { load_scheduled_observer(p); }},
      {"scheduled_observer_mat", ".mat",
       [](const std::filesystem::path& p) { load_scheduled_observer(p); }},
  };
  return all;
}

inline const Reader* find_reader(const std::string& name) {
  for (const Reader& r : readers())
    if (name == r.name) return &r;
  return nullptr;
}

}  // namespace poise::fuzz
