// poise_make_beam_records OUTDIR [--scenarios]: writes the beam test system's four closed-loop
// multisine experiments (tests/support/beam_system.h, default options) as MAT v5 files named
// by the excited input, OUTDIR/u1.mat u2.mat u3.mat d1.mat, and with --scenarios the two
// disturbance scenarios as OUTDIR/scenarios/d_constant.mat and d_10hz.mat (kept apart so that
// OUTDIR/*.mat are exactly the experiments). Prints the files written. Exit codes: 0 done,
// 1 a failure (one line on stderr), 2 usage.
#include <exception>
#include <filesystem>
#include <iostream>
#include <string>

#include "beam_system.h"
#include "poise/io/records.h"

namespace {

constexpr const char* kUsage =
    "usage: poise_make_beam_records OUTDIR [--scenarios]\n"
    "  writes OUTDIR/u1.mat u2.mat u3.mat d1.mat (closed-loop multisine experiments on a\n"
    "  free-free beam, 1 transient + 6 periods of 2000 samples at 4 kHz; estimate with\n"
    "  `poise frf OUTDIR/*.mat --transient 1`), and with --scenarios\n"
    "  OUTDIR/scenarios/d_constant.mat and d_10hz.mat (1 s, 0.5 N at d).\n";

}  // namespace

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  namespace tb = poise::testing_beam;
  std::string outdir;
  bool scenarios = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--scenarios") {
      scenarios = true;
    } else if (a == "-h" || a == "--help") {
      std::cout << kUsage;
      return 0;
    } else if (outdir.empty() && !a.empty() && a[0] != '-') {
      outdir = a;
    } else {
      std::cerr << kUsage;
      return 2;
    }
  }
  if (outdir.empty()) {
    std::cerr << kUsage;
    return 2;
  }
  try {
    fs::create_directories(outdir);
    const auto records = tb::beam_experiments();
    for (const poise::TimeRecord& rec : records) {
      const fs::path p = fs::path(outdir) / (tb::beam_input_name(*rec.excited) + ".mat");
      poise::write_time_record_mat(p, rec);
      std::cout << p.string() << "\n";
    }
    if (scenarios) {
      const fs::path dir = fs::path(outdir) / "scenarios";
      fs::create_directories(dir);
      for (const tb::BeamScenario& s : tb::beam_scenarios()) {
        const fs::path p = dir / (s.name + ".mat");
        poise::write_time_record_mat(p, s.record);
        std::cout << p.string() << "\n";
      }
    }
  } catch (const std::exception& e) {
    std::cerr << "poise_make_beam_records: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
