// Replays the fuzz corpus (fuzz/corpus/<reader>, the seeds) and every input a fuzzer found
// (fuzz/regressions/<reader>) through its reader (fuzz/readers.h): each is read or refused with
// InvalidArgument naming the file; nothing else may escape. Under `make sanitize` this is also
// the sanitizer check of those inputs.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <typeinfo>

#include "../../fuzz/readers.h"
#include "poise/core/error.h"

namespace poise {
namespace {

namespace fs = std::filesystem;

TEST(FuzzRegression, EveryKeptInputIsReadOrRefusedByName) {
  const fs::path root = fs::path(POISE_SOURCE_DIR) / "fuzz";
  const fs::path tmp = fs::path(POISE_BINARY_DIR) / "fuzz-regression";
  fs::create_directories(tmp);
  int inputs = 0;
  for (const fuzz::Reader& r : fuzz::readers()) {
    int seeds = 0;
    for (const char* kind : {"corpus", "regressions"}) {
      const fs::path dir = root / kind / r.name;
      if (!fs::is_directory(dir)) continue;
      for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
        if (!e.is_regular_file()) continue;
        // The readers dispatch on the extension: the input goes under the reader's one.
        const fs::path in = tmp / (std::string(r.name) + r.extension);
        fs::copy_file(e.path(), in, fs::copy_options::overwrite_existing);
        ++inputs;
        seeds += std::string(kind) == "corpus";
        try {
          r.read(in);
        } catch (const InvalidArgument& err) {
          EXPECT_NE(std::string(err.what()).find(in.filename().string()), std::string::npos)
              << r.name << ": " << e.path()
              << ": the refusal does not name the file: " << err.what();
          EXPECT_NE(std::string(kind), "corpus")
              << r.name << ": seed " << e.path() << " refused: " << err.what();
        } catch (const std::exception& err) {
          ADD_FAILURE() << r.name << ": " << e.path() << ": escaped as " << typeid(err).name()
                        << ": " << err.what();
        }
      }
    }
    EXPECT_GE(seeds, 1) << r.name << ": no seed in fuzz/corpus/" << r.name;
  }
  EXPECT_GE(inputs, static_cast<int>(fuzz::readers().size()));
}

}  // namespace
}  // namespace poise
