// FRFs in the Universal File Format, datasets 58 and 58b (see poise/io/uff.h). The record layout
// follows the public UFF description of dataset 58 (records 1–12: five ID lines, the function
// identification, the data form, the abscissa, ordinate numerator, ordinate denominator and
// z-axis characteristics, then the data).
#include "poise/io/uff.h"

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "file_util.h"
#include "poise/core/error.h"
#include "poise/core/format.h"
#include "poise/io/atomic_file.h"

namespace poise {
namespace uff_format {  // named: the io layer is one unity build

using namespace io_detail;

// The file, line by line (\n or \r\n), with the 1-based number of the last line read and the
// byte offset of the next one (binary data is taken by bytes from there).
class Lines {
 public:
  explicit Lines(const std::string& text) : t_(text) {}
  bool next(std::string& line) {
    if (pos_ >= t_.size()) return false;
    std::size_t e = t_.find('\n', pos_);
    if (e == std::string::npos) e = t_.size();
    line.assign(t_, pos_, e - pos_);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    pos_ = e < t_.size() ? e + 1 : e;
    ++line_;
    return true;
  }
  Index line() const { return line_; }
  std::size_t remaining() const { return t_.size() - pos_; }
  const char* here() const { return t_.data() + pos_; }
  void skip(std::size_t n) { pos_ += n; }

 private:
  const std::string& t_;
  std::size_t pos_ = 0;
  Index line_ = 0;
};

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t") - a + 1);
}

bool is_end_marker(const std::string& line) { return trim(line) == "-1"; }

std::vector<std::string> tokens(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  std::string t;
  while (in >> t) out.push_back(t);
  return out;
}

// A whole number, or nullopt; empty text is 0 (blank fixed-width fields).
std::optional<long long> to_int(const std::string& text) {
  const std::string s = trim(text);
  if (s.empty()) return 0;
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (errno != 0 || !end || *end != '\0') return std::nullopt;
  return v;
}

// A real number, also with a Fortran D exponent; nullopt unless all of @p s is read.
std::optional<double> to_double(std::string s) {
  for (char& c : s)
    if (c == 'D' || c == 'd') c = 'E';
  if (s.empty()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (!end || *end != '\0') return std::nullopt;
  return v;
}

std::string column(const std::string& line, std::size_t col, std::size_t width) {
  return col < line.size() ? line.substr(col, width) : std::string();
}

// What record 6 says: the function type and the response / reference (node, direction).
struct Function {
  long long type = 0, rsp_node = 0, rsp_dir = 0, ref_node = 0, ref_dir = 0;
};

// Record 6, in its fixed columns (I5,I10,I5,I10,1X,A10,I10,I4,1X,A10,I10,I4), or free-format
// with ten fields when the columns do not hold whole numbers.
std::optional<Function> parse_function(const std::string& line) {
  Function f;
  const auto t = to_int(column(line, 0, 5)), rn = to_int(column(line, 41, 10)),
             rd = to_int(column(line, 51, 4)), fn = to_int(column(line, 66, 10)),
             fd = to_int(column(line, 76, 4));
  if (t && rn && rd && fn && fd && !trim(column(line, 0, 5)).empty()) {
    f = {*t, *rn, *rd, *fn, *fd};
    return f;
  }
  const std::vector<std::string> tk = tokens(line);
  if (tk.size() != 10) return std::nullopt;
  const auto a = to_int(tk[0]), b = to_int(tk[5]), c = to_int(tk[6]), d = to_int(tk[8]),
             e = to_int(tk[9]);
  if (!(a && b && c && d && e)) return std::nullopt;
  f = {*a, *b, *c, *d, *e};
  return f;
}

// The data type of records 8–11 (their first field, I10).
std::optional<long long> data_type(const std::string& line) {
  const std::vector<std::string> tk = tokens(line);
  if (tk.empty()) return 0;
  if (auto v = to_int(column(line, 0, 10))) return v;
  return to_int(tk[0]);
}

// One FRF record as read.
struct Record {
  Index line = 0;  // where its dataset starts
  Function fn;
  long long ordinate_type = 0, denominator_type = 0;
  std::vector<double> x;
  std::vector<Complex> y;
};

std::string channel_name(long long node, long long dir) {
  // The magnitude as unsigned: llabs of the most negative value is undefined.
  const unsigned long long mag =
      dir < 0 ? 0ULL - static_cast<unsigned long long>(dir) : static_cast<unsigned long long>(dir);
  return std::to_string(node) + ":" + (dir < 0 ? "-" : "+") + std::to_string(mag);
}

std::string pair_name(const Function& f) {
  return "response " + channel_name(f.rsp_node, f.rsp_dir) + " / reference " +
         channel_name(f.ref_node, f.ref_dir);
}

// Splits glued fixed-width numbers ("1.0E+00-2.0E+00") at a sign that follows a digit or '.'.
void split_glued(const std::string& tok, std::vector<std::string>& out) {
  std::size_t start = 0;
  for (std::size_t i = 1; i < tok.size(); ++i) {
    const char c = tok[i], p = tok[i - 1];
    if ((c == '-' || c == '+') && (std::isdigit(static_cast<unsigned char>(p)) || p == '.')) {
      out.push_back(tok.substr(start, i - start));
      start = i;
    }
  }
  out.push_back(tok.substr(start));
}

template <typename T>
T load_value(const char* p, bool swap) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, p, sizeof(T));
  if (swap)
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

// Reads one dataset 58 / 58b after its type line @p head; leaves @p L after its end marker.
Record read_record(const std::filesystem::path& path, Lines& L, const std::string& head,
                   Index start, std::vector<std::string>& warnings) {
  const std::vector<std::string> ht = tokens(head);
  const bool binary = ht[0].size() == 3 && (ht[0][2] == 'b' || ht[0][2] == 'B');
  const std::string at = "dataset 58 at line " + std::to_string(start);
  long long byte_order = 1, fp_format = 2, n_ascii = 11, n_bytes = 0;
  if (binary) {
    const auto field = [&](std::size_t i) -> long long {
      const std::optional<long long> v = i < ht.size() ? to_int(ht[i]) : std::nullopt;
      if (!v)
        fail(path, at +
                       ": the 58b header line needs byte ordering, floating-point format, "
                       "ASCII line count and byte count, got '" +
                       trim(head) + "'");
      return *v;
    };
    byte_order = field(1);
    fp_format = field(2);
    n_ascii = field(3);
    n_bytes = field(4);
    if (byte_order != 1 && byte_order != 2)
      fail(path, at + ": byte ordering " + std::to_string(byte_order) +
                     " (expected 1, little endian, or 2, big endian)");
    if (fp_format != 2)
      fail(path, at + ": floating-point format " + std::to_string(fp_format) +
                     " is not supported (only 2, IEEE 754)");
    if (n_ascii != 11)
      fail(path,
           at + ": expected 11 ASCII header lines, the header says " + std::to_string(n_ascii));
  }
  std::string h[11];
  for (std::string& line : h)
    if (!L.next(line)) fail(path, at + ": truncated in its header (records 1–11)");
  Record rec;
  rec.line = start;
  const std::optional<Function> fn = parse_function(h[5]);
  if (!fn)
    fail(path, "line " + std::to_string(start + 7) +
                   ": record 6 (function identification): cannot read the function type, "
                   "response and reference node and direction");
  rec.fn = *fn;
  const std::vector<std::string> form = tokens(h[6]);
  std::optional<long long> ord = form.size() >= 5 ? to_int(form[0]) : std::nullopt,
                           npts = form.size() >= 5 ? to_int(form[1]) : std::nullopt,
                           spacing = form.size() >= 5 ? to_int(form[2]) : std::nullopt;
  std::optional<double> x0 = form.size() >= 5 ? to_double(form[3]) : std::nullopt,
                        dx = form.size() >= 5 ? to_double(form[4]) : std::nullopt;
  if (!(ord && npts && spacing && x0 && dx))
    fail(path, "line " + std::to_string(start + 8) +
                   ": record 7 (data form): expected the ordinate type, point count, spacing, "
                   "abscissa start and increment, got '" +
                   trim(h[6]) + "'");
  const long long ot = *ord;
  if (ot != 2 && ot != 4 && ot != 5 && ot != 6)
    fail(path, "line " + std::to_string(start + 8) + ": ordinate data type " + std::to_string(ot) +
                   " (expected 2 or 4, real single or double, or 5 or 6, complex single or "
                   "double)");
  if (*spacing != 0 && *spacing != 1)
    fail(path, "line " + std::to_string(start + 8) + ": abscissa spacing " +
                   std::to_string(*spacing) + " (expected 0, uneven, or 1, even)");
  const bool cplx = ot >= 5, single = ot == 2 || ot == 5, even = *spacing == 1;
  const std::optional<long long> abscissa_type = data_type(h[7]), ordinate_type = data_type(h[8]),
                                 denominator_type = data_type(h[9]);
  if (!(abscissa_type && ordinate_type && denominator_type))
    fail(path, "line " + std::to_string(start + 9) +
                   ": records 8–10: cannot read the abscissa's, ordinate's and denominator's data "
                   "types");
  if (*abscissa_type != 0 && *abscissa_type != 1 && *abscissa_type != 18 && rec.fn.type == 4)
    fail(path, at + " (" + pair_name(rec.fn) + "): the abscissa is of data type " +
                   std::to_string(*abscissa_type) + ", not a frequency (18)");
  rec.ordinate_type = *ordinate_type;
  rec.denominator_type = *denominator_type;

  const std::size_t per_point = (cplx ? 2 : 1) + (even ? 0 : 1);
  const std::size_t elem = single ? 4 : 8;
  if (*npts < 1) fail(path, at + ": declares " + std::to_string(*npts) + " points");
  // Every value takes at least two characters (ASCII) or elem bytes (binary): a count beyond
  // the rest of the file is a damaged header, refused before anything is allocated.
  const double need = static_cast<double>(*npts) * static_cast<double>(per_point) *
                      (binary ? static_cast<double>(elem) : 2.0);
  if (need > static_cast<double>(L.remaining()))
    fail(path, at + " (" + pair_name(rec.fn) + "): declares " + std::to_string(*npts) +
                   " points, more than the rest of the file holds: truncated");
  const std::size_t total = static_cast<std::size_t>(*npts) * per_point;
  std::vector<double> v;
  v.reserve(total);
  std::string line;
  if (binary) {
    const std::size_t bytes = total * elem;
    if (n_bytes != static_cast<long long>(bytes))
      warnings.push_back(path.filename().string() + ": " + at + " declares " +
                         std::to_string(n_bytes) + " bytes, its " + std::to_string(*npts) +
                         " points take " + std::to_string(bytes) + ": read by its point count");
    const bool swap = (byte_order == 1) != (std::endian::native == std::endian::little);
    for (std::size_t i = 0; i < total; ++i) {
      const char* p = L.here() + i * elem;
      v.push_back(single ? static_cast<double>(load_value<float>(p, swap))
                         : load_value<double>(p, swap));
    }
    L.skip(bytes);
    bool ended = false;
    while (L.next(line)) {
      if (trim(line).empty()) continue;
      ended = is_end_marker(line);
      break;
    }
    if (!ended)
      fail(path, at + " (" + pair_name(rec.fn) + "): no end marker '-1' after its " +
                     std::to_string(bytes) + " bytes of data: truncated or a wrong point count");
  } else {
    bool ended = false;
    std::vector<std::string> parts;
    while (L.next(line)) {
      if (is_end_marker(line)) {
        ended = true;
        break;
      }
      for (const std::string& tok : tokens(line)) {
        parts.clear();
        split_glued(tok, parts);
        for (const std::string& s : parts) {
          const std::optional<double> x = to_double(s);
          if (!x) fail(path, "line " + std::to_string(L.line()) + ": '" + s + "' is not a number");
          if (v.size() == total)
            fail(path, at + " (" + pair_name(rec.fn) + "): more values than its " +
                           std::to_string(*npts) + " points (line " + std::to_string(L.line()) +
                           ")");
          v.push_back(*x);
        }
      }
    }
    if (!ended)
      fail(path, at + " (" + pair_name(rec.fn) + "): no end marker '-1': the file is truncated");
    if (v.size() < total)
      fail(path, at + " (" + pair_name(rec.fn) + "): declares " + std::to_string(*npts) +
                     " points (" + std::to_string(total) + " values), holds " +
                     std::to_string(v.size()) + ": truncated");
  }
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      fail(path, at + " (" + pair_name(rec.fn) + "): value " + std::to_string(i + 1) +
                     " is not finite (NaN or Inf)");
  rec.x.resize(static_cast<std::size_t>(*npts));
  rec.y.resize(static_cast<std::size_t>(*npts));
  for (std::size_t k = 0; k < rec.x.size(); ++k) {
    const double* p = v.data() + k * per_point;
    std::size_t i = 0;
    rec.x[k] = even ? *x0 + static_cast<double>(k) * *dx : p[i++];
    rec.y[k] = cplx ? Complex(p[i], p[i + 1]) : Complex(p[i], 0.0);
  }
  return rec;
}

std::optional<OutputKind> kind_of_type(long long t) {
  switch (t) {
    case 8:
      return OutputKind::kDisplacement;
    case 11:
      return OutputKind::kVelocity;
    case 12:
      return OutputKind::kAcceleration;
    default:
      return std::nullopt;
  }
}

}  // namespace uff_format

FrfEstimate load_frf_uff(const std::filesystem::path& path) {
  using namespace uff_format;
  if (!std::filesystem::exists(path)) fail(path, "no such file");
  const std::string text = read_file(path);
  Lines L(text);
  std::vector<Record> recs;
  std::vector<std::string> warnings;
  Index other_functions = 0;
  std::string line;
  while (L.next(line)) {
    if (trim(line).empty()) continue;
    if (!is_end_marker(line))
      fail(path, "line " + std::to_string(L.line()) +
                     ": expected '-1', the start of a dataset, got '" + trim(line).substr(0, 40) +
                     "'");
    const Index start = L.line();
    std::string head;
    if (!L.next(head) || tokens(head).empty())
      fail(path,
           "line " + std::to_string(start) + ": a dataset marker without a dataset: truncated");
    const std::string type = tokens(head)[0];
    if (type == "58" || type == "58b" || type == "58B") {
      Record r = read_record(path, L, head, start, warnings);
      if (r.fn.type == 4)
        recs.push_back(std::move(r));
      else
        ++other_functions;
      continue;
    }
    // Another dataset: skipped to its end marker.
    bool ended = false;
    while (L.next(line))
      if (is_end_marker(line)) {
        ended = true;
        break;
      }
    if (!ended)
      fail(path, "dataset " + type + " at line " + std::to_string(start) +
                     ": no end marker '-1': the file is truncated");
  }
  if (recs.empty())
    fail(path, "no dataset-58 record of function type 4 (frequency response function)" +
                   (other_functions ? " (" + std::to_string(other_functions) +
                                          " records of other function types)"
                                    : std::string()));
  if (other_functions)
    warnings.push_back(path.filename().string() + ": " + std::to_string(other_functions) +
                       " dataset-58 records of other function types than 4 (FRF) skipped");

  // The channels in the order they first appear; every pair once; one abscissa.
  std::map<std::pair<long long, long long>, Index> out_index, in_index;
  std::vector<Channel> outs, ins;
  for (const Record& r : recs) {
    const auto o = std::make_pair(r.fn.rsp_node, r.fn.rsp_dir);
    const auto i = std::make_pair(r.fn.ref_node, r.fn.ref_dir);
    if (!out_index.count(o)) {
      out_index[o] = static_cast<Index>(outs.size());
      outs.push_back({channel_name(o.first, o.second), "y"});
    }
    if (!in_index.count(i)) {
      in_index[i] = static_cast<Index>(ins.size());
      ins.push_back({channel_name(i.first, i.second), "u"});
    }
  }
  const Index p = static_cast<Index>(outs.size()), m = static_cast<Index>(ins.size());
  const std::vector<double>& x0 = recs.front().x;
  const Index K = static_cast<Index>(x0.size());
  const double xscale = std::max(1.0, std::abs(x0.back()));
  std::vector<CMatrix> G(static_cast<std::size_t>(K), CMatrix::Zero(p, m));
  std::vector<Index> seen(static_cast<std::size_t>(p * m), 0);  // the line of each pair's record
  std::vector<std::optional<OutputKind>> kinds(static_cast<std::size_t>(p));
  for (const Record& r : recs) {
    const std::string at =
        "dataset 58 at line " + std::to_string(r.line) + " (" + pair_name(r.fn) + ")";
    if (static_cast<Index>(r.x.size()) != K)
      fail(path, at + ": " + std::to_string(r.x.size()) + " lines, the first record has " +
                     std::to_string(K));
    for (Index k = 0; k < K; ++k)
      if (std::abs(r.x[static_cast<std::size_t>(k)] - x0[static_cast<std::size_t>(k)]) >
          1e-6 * xscale)
        fail(path, at + ": its abscissa differs from the first record's at point " +
                       std::to_string(k + 1) + " (" +
                       format_number(r.x[static_cast<std::size_t>(k)]) + " vs " +
                       format_number(x0[static_cast<std::size_t>(k)]) + " Hz)");
    const Index i = out_index[{r.fn.rsp_node, r.fn.rsp_dir}];
    const Index j = in_index[{r.fn.ref_node, r.fn.ref_dir}];
    Index& s = seen[static_cast<std::size_t>(i + p * j)];
    if (s)
      fail(path,
           at + ": the pair appears twice (also in the dataset at line " + std::to_string(s) + ")");
    s = r.line;
    for (Index k = 0; k < K; ++k)
      G[static_cast<std::size_t>(k)](i, j) = r.y[static_cast<std::size_t>(k)];
    if (const std::optional<OutputKind> kind = kind_of_type(r.ordinate_type)) {
      std::optional<OutputKind>& have = kinds[static_cast<std::size_t>(i)];
      if (have && *have != *kind)
        fail(path, at + ": the ordinate is a " + output_kind_name(*kind) + ", other records of " +
                       outs[static_cast<std::size_t>(i)].name + " hold a " +
                       output_kind_name(*have));
      have = kind;
    } else if (r.ordinate_type != 0 && r.ordinate_type != 1) {
      fail(path, at + ": the ordinate is of data type " + std::to_string(r.ordinate_type) +
                     " (expected 8 displacement, 11 velocity, 12 acceleration, or 0/1 unknown)");
    }
    if (r.denominator_type != 0 && r.denominator_type != 1 && r.denominator_type != 9 &&
        r.denominator_type != 13)
      warnings.push_back(path.filename().string() + ": " + at +
                         ": the ordinate's denominator is of data type " +
                         std::to_string(r.denominator_type) + ", not a force (13)");
  }
  for (Index j = 0; j < m; ++j)
    for (Index i = 0; i < p; ++i)
      if (!seen[static_cast<std::size_t>(i + p * j)])
        fail(path, "no record for response " + outs[static_cast<std::size_t>(i)].name +
                       " / reference " + ins[static_cast<std::size_t>(j)].name + " (the FRF is " +
                       std::to_string(p) + " responses × " + std::to_string(m) +
                       " references; every pair needs one record)");
  FrfEstimate est;
  try {
    est.frf = FrfData(Eigen::Map<const Vector>(x0.data(), K), std::move(G), ins, outs);
  } catch (const InvalidArgument& e) {
    fail(path, std::string("the abscissa: ") + e.what());
  }
  est.level = 0.95;
  est.variance_source = FrfVarianceSource::kNone;
  est.input_kind = InputKind::kMeasured;
  est.warnings = warnings;
  drop_zero_hz_line(est);
  if (est.frf.num_frequencies() == 0) fail(path, "no line above 0 Hz");
  const bool any_kind =
      std::any_of(kinds.begin(), kinds.end(), [](const auto& k) { return k.has_value(); });
  if (any_kind) {
    std::vector<OutputKind> k;
    for (const auto& x : kinds) k.push_back(x.value_or(OutputKind::kDisplacement));
    try {
      to_displacement(est, k);
    } catch (const InvalidArgument& e) {
      fail(path, e.what());
    }
  }
  return est;
}

namespace uff_format {

std::string padded(const std::string& s) {
  std::string out = s.substr(0, 80);
  out.resize(80, ' ');
  return out + "\n";
}

std::string printf_line(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string printf_line(const char* fmt, ...) {
  char buf[256];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  return std::string(buf) + "\n";
}

}  // namespace uff_format

void save_frf_uff(const std::filesystem::path& path, const FrfEstimate& est,
                  const UffWriteOptions& o) {
  using namespace uff_format;
  const FrfData& f = est.frf;
  const Index p = f.num_outputs(), m = f.num_inputs(), K = f.num_frequencies();
  POISE_THROW_UNLESS(K >= 1, path.string() + ": no line to write");
  POISE_THROW_UNLESS(o.kinds.empty() || static_cast<Index>(o.kinds.size()) == p,
                     path.string() + ": expected " + std::to_string(p) +
                         " output kinds (one per output), got " + std::to_string(o.kinds.size()));
  const Vector& fr = f.freq_hz();
  const double dx = K > 1 ? (fr(K - 1) - fr(0)) / static_cast<double>(K - 1) : 0.0;
  bool even = K > 1;
  for (Index k = 0; even && k < K; ++k)
    even = std::abs(fr(0) + static_cast<double>(k) * dx - fr(k)) <= 1e-9 * std::abs(fr(K - 1));
  const int ord_type = o.single_precision ? 5 : 6;
  const std::size_t per_point = even ? 2 : 3, elem = o.single_precision ? 4 : 8;
  std::string out;
  for (Index j = 0; j < m; ++j)
    for (Index i = 0; i < p; ++i) {
      const OutputKind kind =
          o.kinds.empty() ? OutputKind::kDisplacement : o.kinds[static_cast<std::size_t>(i)];
      std::vector<double> v;
      for (Index k = 0; k < K; ++k) {
        const Complex jw(0.0, 2.0 * M_PI * fr(k));
        const Complex g = f.at(k)(i, j) * (kind == OutputKind::kVelocity       ? jw
                                           : kind == OutputKind::kAcceleration ? jw * jw
                                                                               : Complex(1.0));
        if (!even) v.push_back(fr(k));
        v.push_back(g.real());
        v.push_back(g.imag());
      }
      const std::string on = f.outputs()[static_cast<std::size_t>(i)].name,
                        in = f.inputs()[static_cast<std::size_t>(j)].name;
      out += "    -1\n";
      if (o.binary)
        out += printf_line("    58b%6d%6d%12d%12lld%6d%6d%12d%12d", 1, 2, 11,
                           static_cast<long long>(v.size() * elem), 0, 0, 0, 0);
      else
        out += "    58\n";
      out += padded("poise FRF");
      out += padded("G(" + on + ", " + in + ")");
      out += padded("NONE");
      out += padded("NONE");
      out += padded("NONE");
      out += printf_line("%5d%10lld%5d%10d %-10.10s%10lld%4d %-10.10s%10lld%4d", 4,
                         static_cast<long long>(1 + i + p * j), 1, 0, on.c_str(),
                         static_cast<long long>(i + 1), 1, in.c_str(),
                         static_cast<long long>(j + 1), 1);
      out += printf_line("%10d%10lld%10d%13.5E%13.5E%13.5E", ord_type, static_cast<long long>(K),
                         even ? 1 : 0, even ? fr(0) : 0.0, even ? dx : 0.0, 0.0);
      out += printf_line("%10d%5d%5d%5d %-20s %-20s", 18, 0, 0, 0, "Frequency", "Hz");
      const int ot = kind == OutputKind::kVelocity       ? 11
                     : kind == OutputKind::kAcceleration ? 12
                                                         : 8;
      const char* label = kind == OutputKind::kVelocity       ? "Velocity"
                          : kind == OutputKind::kAcceleration ? "Acceleration"
                                                              : "Displacement";
      const char* unit = kind == OutputKind::kVelocity       ? "m/s"
                         : kind == OutputKind::kAcceleration ? "m/s^2"
                                                             : "m";
      out += printf_line("%10d%5d%5d%5d %-20s %-20s", ot, 1, 0, 0, label, unit);
      out += printf_line("%10d%5d%5d%5d %-20s %-20s", 13, 0, 1, 0, "Force", "N");
      out += printf_line("%10d%5d%5d%5d %-20s %-20s", 0, 0, 0, 0, "NONE", "NONE");
      if (o.binary) {
        const bool swap = std::endian::native != std::endian::little;
        for (double x : v) {
          unsigned char b[8];
          if (o.single_precision) {
            const float fl = static_cast<float>(x);
            std::memcpy(b, &fl, 4);
          } else {
            std::memcpy(b, &x, 8);
          }
          if (swap)
            for (std::size_t a = 0; a < elem / 2; ++a) std::swap(b[a], b[elem - 1 - a]);
          out.append(reinterpret_cast<const char*>(b), elem);
        }
      } else if (o.single_precision) {  // 6E13.5
        for (std::size_t a = 0; a < v.size(); ++a)
          out += printf_line("%13.5E", v[a]).substr(0, 13) +
                 (a % 6 == 5 || a + 1 == v.size() ? "\n" : "");
      } else {  // even: 4E20.12; uneven: E13.5, 2E20.12 per point
        for (std::size_t a = 0; a < v.size(); ++a) {
          const bool abscissa = !even && a % per_point == 0;
          out += printf_line(abscissa ? "%13.5E" : "%20.12E", v[a]).substr(0, abscissa ? 13 : 20);
          const bool eol = even ? (a % 4 == 3) : (a % per_point == per_point - 1);
          if (eol || a + 1 == v.size()) out += "\n";
        }
      }
      out += "    -1\n";
    }
  write_file_atomic(path, out);
}

}  // namespace poise
