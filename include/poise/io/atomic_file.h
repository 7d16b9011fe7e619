/// @file
/// Whole-or-nothing file output: data is written to a temporary file beside the target and
/// renamed over it only when complete, so a failure never leaves a half-written file.
#pragma once

#include <filesystem>
#include <functional>
#include <string>

namespace poise {

/// Writes @p contents to @p path atomically (temporary file + fsync + rename). Creates missing
/// parent directories. Throws std::runtime_error naming the path on failure.
void write_file_atomic(const std::filesystem::path& path, const std::string& contents);

/// Calls @p writer with a temporary path beside @p path (for libraries that write files
/// themselves, e.g. matio), then renames it over @p path; the temporary is removed if
/// @p writer throws.
void write_file_atomic_with(const std::filesystem::path& path,
                            const std::function<void(const std::filesystem::path& tmp)>& writer);

/// Checks that @p path names a file that can be opened for reading. Throws InvalidArgument
/// naming the path when it does not exist ("no such file"), is a directory ("is a directory,
/// expected a file") or cannot be opened (the system's reason, e.g. "Permission denied").
/// Every reader of the io layer (records, FRFs, models, observers, controllers, excitations,
/// configurations, report data) calls it before it opens a file, through read_file or the MAT
/// reader.
void require_readable_file(const std::filesystem::path& path);

/// Reads a whole file; throws InvalidArgument naming the path when it cannot be read
/// (require_readable_file, then any error while reading).
std::string read_file(const std::filesystem::path& path);

}  // namespace poise
