// libFuzzer harness of one reader (POISE_FUZZ_READER, a name of readers.h): the input is written
// to a file with the reader's extension and read. A refusal (InvalidArgument, as every reader
// documents for a malformed file) is the expected outcome; anything else that escapes, a crash,
// a sanitizer report, a leak, a slow input or too much memory is a finding.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "poise/core/error.h"
#include "readers.h"

namespace {

const poise::fuzz::Reader& reader() {
  static const poise::fuzz::Reader* r = poise::fuzz::find_reader(POISE_FUZZ_READER);
  if (!r) {
    std::fprintf(stderr, "fuzz: unknown reader %s\n", POISE_FUZZ_READER);
    std::abort();
  }
  return *r;
}

const std::filesystem::path& input_path() {
  static const std::filesystem::path p = [] {
    std::error_code ec;
    std::filesystem::path dir = "/dev/shm";
    if (!std::filesystem::is_directory(dir, ec)) dir = std::filesystem::temp_directory_path();
    return dir / ("poise-fuzz-" + std::string(POISE_FUZZ_READER) + "-" +
                  std::to_string(::getpid()) + reader().extension);
  }();
  return p;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path& path = input_path();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  if (size && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  try {
    reader().read(path);
  } catch (const poise::InvalidArgument&) {
    // refused by name: the expected outcome for a malformed file
  }
  return 0;
}
