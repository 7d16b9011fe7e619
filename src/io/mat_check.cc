#include "mat_check.h"

#include <zlib.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "poise/core/error.h"

namespace poise::io_detail {
namespace {

// MAT v5 data types and array classes (MATLAB, "MAT-File Format", Level 5).
enum : std::uint32_t {
  miINT8 = 1,
  miUINT8 = 2,
  miINT16 = 3,
  miUINT16 = 4,
  miINT32 = 5,
  miUINT32 = 6,
  miSINGLE = 7,
  miDOUBLE = 9,
  miINT64 = 12,
  miUINT64 = 13,
  miMATRIX = 14,
  miCOMPRESSED = 15,
  miUTF8 = 16,
  miUTF16 = 17,
  miUTF32 = 18
};
enum : std::uint32_t { mxCELL = 1, mxSTRUCT = 2, mxOBJECT = 3, mxCHAR = 4, mxSPARSE = 5 };

std::uint32_t type_size(std::uint32_t t) {
  switch (t) {
    case miINT8:
    case miUINT8:
    case miUTF8:
      return 1;
    case miINT16:
    case miUINT16:
    case miUTF16:
      return 2;
    case miINT32:
    case miUINT32:
    case miSINGLE:
    case miUTF32:
      return 4;
    case miDOUBLE:
    case miINT64:
    case miUINT64:
      return 8;
    default:
      return 0;
  }
}

class Checker {
 public:
  Checker(const std::filesystem::path& path, double cap) : path_(path), cap_(cap) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw InvalidArgument(path_.string() + ": " + what + " (a damaged MAT file)");
  }

  std::uint32_t u32(const unsigned char* p) const {
    std::uint32_t v;
    std::memcpy(&v, p, 4);
    return swap_ ? __builtin_bswap32(v) : v;
  }

  struct Tag {
    std::uint32_t type = 0, bytes = 0;
    std::size_t header = 8;  // tag bytes before the data: 8, or 4 for the small element format
  };

  // The tag at @p p with @p left bytes to the end of the enclosing element.
  Tag tag(const unsigned char* p, std::size_t left, const std::string& where) const {
    if (left < 8) fail(where + ": truncated element tag");
    Tag t;
    t.type = u32(p);
    t.bytes = u32(p + 4);
    if (t.type >> 16) {  // small data element: type and size in 4 bytes, data in the next 4
      t.bytes = t.type >> 16;
      t.type &= 0xffff;
      t.header = 4;
      if (t.bytes > 4) fail(where + ": small element of " + std::to_string(t.bytes) + " bytes");
    } else if (t.bytes > left - 8) {
      fail(where + ": element declares " + std::to_string(t.bytes) + " bytes, " +
           std::to_string(left - 8) + " are left");
    }
    return t;
  }

  // Bytes from the start of a tag to the next tag (data padded to 8 bytes).
  static std::size_t span(const Tag& t) {
    if (t.header == 4) return 8;
    return 8 + ((static_cast<std::size_t>(t.bytes) + 7) & ~std::size_t(7));
  }

  // One miMATRIX element's contents, p[0, n).
  void matrix(const unsigned char* p, std::size_t n, const std::string& where, int depth) {
    if (depth > 16) fail(where + ": arrays nested more than 16 deep");
    if (n == 0) return;  // an empty array (e.g. an empty cell)
    std::size_t at = 0;
    const auto next = [&](const char* what) {
      const Tag t = tag(p + at, n - at, where + " " + what);
      const unsigned char* data = p + at + t.header;
      at = std::min(n, at + span(t));
      return std::pair<Tag, const unsigned char*>(t, data);
    };
    const auto [flags, fdata] = next("array flags");
    if (flags.type != miUINT32 || flags.bytes != 8) fail(where + ": bad array flags");
    const std::uint32_t cls = u32(fdata) & 0xff;
    const bool complex = u32(fdata) & 0x0800;
    const auto [dims, ddata] = next("dimensions");
    if (dims.type != miINT32 || dims.bytes < 8 || dims.bytes % 4 || dims.bytes > 4 * 32)
      fail(where + ": bad dimensions");
    double elems = 1.0;
    for (std::uint32_t i = 0; i < dims.bytes / 4; ++i) {
      const auto d = static_cast<std::int32_t>(u32(ddata + 4 * i));
      if (d < 0) fail(where + ": negative dimension");
      elems *= d;
    }
    const auto [name, ndata] = next("name");
    if (name.type != miINT8 && name.type != miUINT8) fail(where + ": bad array name");
    std::string nm(reinterpret_cast<const char*>(ndata), name.bytes);
    const std::string var = where + (nm.empty() ? "" : " '" + nm + "'");
    if (elems * 8.0 > cap_ && cls != mxCHAR)
      fail(var + ": " + std::to_string(static_cast<double>(elems)) +
           " elements, above the per-variable cap");
    // A data element of this array, of a known type: its tag and its type's size in bytes.
    const auto data_part = [&](const char* what) {
      const Tag d = next(what).first;
      const std::uint32_t s = type_size(d.type);
      if (s == 0) fail(var + ": unknown data type " + std::to_string(d.type));
      return std::pair<Tag, std::uint32_t>(d, s);
    };
    if (cls == mxCELL) {
      for (double i = 0; i < elems; ++i) {
        const auto [c, cdata] = next("cell");
        if (c.type != miMATRIX) fail(var + ": a cell that is not an array");
        matrix(cdata, c.bytes, var + " cell", depth + 1);
      }
      return;
    }
    if (cls == mxOBJECT)
      fail(var + ": a MATLAB object (class 3) is not read; save the file without it");
    if (cls == mxSTRUCT) {
      const auto [len, ldata] = next("field name length");
      const std::uint32_t flen = len.bytes >= 4 ? u32(ldata) : 0;
      const auto [names, sdata] = next("field names");
      (void)sdata;
      if (flen == 0 || names.bytes % flen) fail(var + ": bad field names");
      const double fields = names.bytes / flen;
      for (double i = 0; i < elems * fields; ++i) {
        const auto [f, fd] = next("field");
        if (f.type != miMATRIX) fail(var + ": a field that is not an array");
        matrix(fd, f.bytes, var + " field", depth + 1);
      }
      return;
    }
    if (cls == mxSPARSE) {
      // Row indices, column starts, then the real (and imaginary) values. matio allocates each
      // part by its tag's byte count, so every tag must fit inside this element. poise refuses
      // a sparse array after reading it; a file may still hold one it does not ask for.
      const char* parts[] = {"row indices", "column starts", "real part", "imaginary part"};
      for (int part = 0; part < (complex ? 4 : 3); ++part) data_part(parts[part]);
      return;
    }
    // Function handles, objects and opaque classes (MATLAB strings, tables): matio reads
    // them through paths that leak on damaged data, and poise reads none of them.
    if (cls < mxCELL || cls > 15)
      fail(var + ": MATLAB class " + std::to_string(cls) +
           " (a function handle, object or opaque value) is not read; save the file without it");
    for (int part = 0; part < (complex ? 2 : 1); ++part) {
      const auto [d, s] = data_part(part ? "imaginary part" : "real part");
      const double want = elems * s;
      const bool exact = !(cls == mxCHAR && d.type == miUTF8);
      if (exact ? d.bytes != want : d.bytes < elems)
        fail(var + ": its dimensions declare " + std::to_string(static_cast<double>(want)) +
             " bytes of data, the element holds " + std::to_string(d.bytes));
    }
  }

  // Inflates a miCOMPRESSED element, at most cap bytes.
  std::vector<unsigned char> inflate_element(const unsigned char* p, std::size_t n,
                                             const std::string& where) const {
    std::vector<unsigned char> out;
    z_stream zs{};
    if (inflateInit(&zs) != Z_OK) fail(where + ": zlib cannot start");
    zs.next_in = const_cast<unsigned char*>(p);
    zs.avail_in = static_cast<uInt>(n);
    unsigned char buf[65536];
    int rc = Z_OK;
    while (rc != Z_STREAM_END) {
      zs.next_out = buf;
      zs.avail_out = sizeof buf;
      rc = inflate(&zs, Z_NO_FLUSH);
      if (rc != Z_OK && rc != Z_STREAM_END) {
        inflateEnd(&zs);
        fail(where + ": compressed data is corrupt (zlib " + std::to_string(rc) + ")");
      }
      out.insert(out.end(), buf, buf + (sizeof buf - zs.avail_out));
      if (static_cast<double>(out.size()) > cap_) {
        inflateEnd(&zs);
        fail(where + ": inflates to more than the per-variable cap");
      }
      if (rc == Z_OK && zs.avail_in == 0 && zs.avail_out != 0) {
        inflateEnd(&zs);
        fail(where + ": compressed data ends early");
      }
    }
    inflateEnd(&zs);
    return out;
  }

  // A top-level (or inflated) element sequence.
  void elements(const unsigned char* p, std::size_t n, std::size_t base, bool inflated) {
    std::size_t at = 0;
    int index = 0;
    while (at < n) {
      const std::string where =
          "element " + std::to_string(++index) + " at byte " + std::to_string(base + at);
      if (n - at < 8 && !inflated) {
        // Trailing padding of fewer than 8 bytes is tolerated only if zero.
        for (std::size_t i = at; i < n; ++i)
          if (p[i]) fail(where + ": truncated element tag");
        return;
      }
      const Tag t = tag(p + at, n - at, where);
      const unsigned char* data = p + at + t.header;
      if (t.type == miCOMPRESSED) {
        const std::vector<unsigned char> z = inflate_element(data, t.bytes, where);
        elements(z.data(), z.size(), base + at, true);
        at += 8 + t.bytes;  // compressed elements are not padded
      } else if (t.type == miMATRIX) {
        matrix(data, t.bytes, where, 0);
        at += span(t);
      } else {
        fail(where + ": unexpected top-level data type " + std::to_string(t.type));
      }
      if (inflated) return;  // one array per compressed element
    }
  }

  void run() {
    std::ifstream in(path_, std::ios::binary);
    if (!in) fail("cannot open");
    const std::vector<unsigned char> f((std::istreambuf_iterator<char>(in)),
                                       std::istreambuf_iterator<char>());
    if (f.size() < 128) fail("shorter than the 128-byte MAT header");
    if (std::memcmp(f.data(), "MATLAB", 6) != 0)
      fail("no MAT v5 header ('MATLAB 5.0 MAT-file'; MAT v4 files are not read)");
    if (f[126] == 'I' && f[127] == 'M')
      swap_ = false;
    else if (f[126] == 'M' && f[127] == 'I')
      swap_ = true;
    else
      fail("bad endian indicator in the header");
    // The version decides, as in matio: 0x0200 is v7.3 (HDF5 reads and checks it), 0x0100 v5.
    const unsigned version = swap_ ? (f[124] << 8 | f[125]) : (f[125] << 8 | f[124]);
    if (version == 0x0200) return;
    if (version != 0x0100) fail("unknown MAT version " + std::to_string(version));
    elements(f.data() + 128, f.size() - 128, 128, false);
  }

 private:
  std::filesystem::path path_;
  double cap_;
  bool swap_ = false;
};

}  // namespace

void check_mat_file(const std::filesystem::path& path, double cap_bytes) {
  Checker(path, cap_bytes).run();
}

}  // namespace poise::io_detail
