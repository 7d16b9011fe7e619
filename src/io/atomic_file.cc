#include "poise/io/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

#include "poise/core/error.h"

namespace poise {
namespace {

std::filesystem::path temporary_beside(const std::filesystem::path& path) {
  std::random_device rd;
  std::ostringstream name;
  name << "." << path.filename().string() << ".tmp" << std::hex << rd() << rd();
  return path.parent_path() / name.str();
}

void ensure_parent(const std::filesystem::path& path) {
  const auto parent = path.parent_path();
  if (!parent.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(parent, ec);
    if (ec)
      throw std::runtime_error(parent.string() + ": cannot create directory: " + ec.message());
  }
}

}  // namespace

void write_file_atomic_with(const std::filesystem::path& path,
                            const std::function<void(const std::filesystem::path& tmp)>& writer) {
  ensure_parent(path);
  const auto tmp = temporary_beside(path);
  try {
    writer(tmp);
    const int fd = ::open(tmp.c_str(), O_RDONLY);
    if (fd >= 0) {
      ::fsync(fd);
      ::close(fd);
    }
    std::filesystem::rename(tmp, path);
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw;
  }
}

void write_file_atomic(const std::filesystem::path& path, const std::string& contents) {
  write_file_atomic_with(path, [&](const std::filesystem::path& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(path.string() + ": cannot write: " + std::strerror(errno));
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.close();
    if (!out) throw std::runtime_error(path.string() + ": write failed: " + std::strerror(errno));
  });
}

void require_readable_file(const std::filesystem::path& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (st.type() == fs::file_type::not_found)
    throw InvalidArgument(path.string() + ": no such file");
  if (ec) throw InvalidArgument(path.string() + ": cannot read: " + ec.message());
  if (fs::is_directory(st))
    throw InvalidArgument(path.string() + ": is a directory, expected a file");
  // Opening decides what the permission bits and the file system allow (root reads anything).
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) {
    throw InvalidArgument(path.string() + ": cannot open for reading: " + std::strerror(errno));
  }
  std::fclose(f);
}

std::string read_file(const std::filesystem::path& path) {
  require_readable_file(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw InvalidArgument(path.string() + ": cannot open for reading: " + std::strerror(errno));
  }
  std::ostringstream ss;
  try {
    ss << in.rdbuf();
  } catch (const std::exception& e) {  // libstdc++ throws std::ios_base::failure from underflow
    throw InvalidArgument(path.string() + ": read failed: " + e.what());
  }
  if (in.bad()) throw InvalidArgument(path.string() + ": read failed: " + std::strerror(errno));
  return ss.str();
}

}  // namespace poise
