// A structural check of MAT v5 files before matio reads them (docs/hardening.md).
//
// matio takes the sizes in a file's element tags and array headers on trust: a few damaged
// bytes make it allocate gigabytes (a dimension or a byte count read from the wrong place) or
// read past the data. check_mat_file walks the element tree first and refuses, naming the file
// and the element, any size that does not fit: every element inside its parent, every array's
// data exactly what its dimensions declare, compressed elements inflated (zlib) with the
// per-variable cap as the bound. v7.3 files (HDF5) are left to HDF5, which checks its own
// structure; v4 files are refused.
#pragma once

#include <filesystem>

namespace poise::io_detail {

/// Throws InvalidArgument ("FILE: …") when @p path is not a well-formed MAT v5 or v7.3 file, or
/// a variable's decoded size exceeds @p cap_bytes.
void check_mat_file(const std::filesystem::path& path, double cap_bytes);

}  // namespace poise::io_detail
