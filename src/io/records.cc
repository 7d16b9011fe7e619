// Experiment records, FRF estimates and fitted models in MAT (matio), CSV and JSON files.
// Layouts are documented in docs/formats.md and include/poise/io/records.h.
#include "poise/io/records.h"

#include <matio.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "file_util.h"
#include "json_util.h"
#include "poise/core/error.h"
#include "poise/core/format.h"
#include "poise/io/atomic_file.h"
#include "poise/io/auto_output.h"
#include "poise/io/uff.h"

namespace poise {
namespace {

using json = nlohmann::json;
namespace fs = std::filesystem;
using namespace io_detail;

// 17 significant digits: every double reads back exactly (the numbers of a CSV record).
constexpr int kExactDigits = std::numeric_limits<double>::max_digits10;

std::vector<Channel> channels_from(const std::vector<std::string>& names, const std::string& prefix,
                                   Index n, const std::string& group) {
  if (names.empty()) return make_channels(prefix, n, group);
  std::vector<Channel> c;
  for (const auto& s : names) c.push_back({s, group});
  return c;
}

// Resolves `excited` (a name or a 1-based index) against [u; d].
Index resolve_excited(const fs::path& file, const TimeRecord& rec,
                      const std::string& name_or_index) {
  const Index m = rec.u.cols() + rec.d.cols();
  std::vector<Channel> in = rec.u_channels;
  in.insert(in.end(), rec.d_channels.begin(), rec.d_channels.end());
  for (size_t i = 0; i < in.size(); ++i)
    if (in[i].name == name_or_index) return static_cast<Index>(i);
  char* end = nullptr;
  const double v = std::strtod(name_or_index.c_str(), &end);
  if (end && *end == '\0' && !name_or_index.empty()) {
    if (v != std::floor(v) || v < 1 || v > static_cast<double>(m))
      fail(file, "variable 'excited': expected a 1-based input index in 1 … " + std::to_string(m) +
                     ", got " + name_or_index);
    return static_cast<Index>(v) - 1;
  }
  fail(file, "variable 'excited': '" + name_or_index + "' names no input of [u; d]");
}

void finish_record(const fs::path& file, TimeRecord& rec) {
  const auto check_rows = [&](const char* name, const Matrix& m) {
    if (m.size() && m.rows() != rec.u.rows())
      fail(file, std::string("variable '") + name + "': expected " + std::to_string(rec.u.rows()) +
                     " rows (samples, as u), got " + std::to_string(m.rows()));
  };
  check_rows("y", rec.y);
  check_rows("r", rec.r);
  check_rows("z", rec.z);
  check_rows("d", rec.d);
  try {
    rec.validate();
  } catch (const InvalidArgument& e) {
    fail(file, e.what());
  }
}

// A list of output kinds, one word for every column or one per column ("acceleration" or
// "velocity, acceleration"); @p what names the variable or header line.
std::vector<OutputKind> parse_kinds(const fs::path& file, const std::vector<std::string>& words,
                                    Index columns, const std::string& what) {
  std::vector<OutputKind> out;
  try {
    for (const std::string& w : words) out.push_back(parse_output_kind(w, what));
  } catch (const InvalidArgument& e) {
    fail(file, e.what());
  }
  if (out.size() == 1 && columns > 1) out.assign(static_cast<size_t>(columns), out.front());
  if (!out.empty() && static_cast<Index>(out.size()) != columns)
    fail(file, what + ": expected one kind for every column or one per column (" +
                   std::to_string(columns) + "), got " + std::to_string(out.size()));
  return out;
}

InputKind input_kind_of(const fs::path& file, const std::string& word, const std::string& what) {
  try {
    return parse_input_kind(word, what);
  } catch (const InvalidArgument& e) {
    fail(file, e.what());
  }
}

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string w;
  while (std::getline(ss, w, ',')) {
    w.erase(0, w.find_first_not_of(" \t"));
    w.erase(w.find_last_not_of(" \t") + 1);
    out.push_back(w);
  }
  return out;
}

bool all_displacement(const std::vector<OutputKind>& k) {
  return std::all_of(k.begin(), k.end(),
                     [](OutputKind x) { return x == OutputKind::kDisplacement; });
}

std::vector<std::string> kind_words(const std::vector<OutputKind>& k) {
  std::vector<std::string> w;
  for (OutputKind x : k) w.push_back(output_kind_name(x));
  return w;
}

std::string join_words(const std::vector<std::string>& w) {
  std::string s;
  for (size_t i = 0; i < w.size(); ++i) s += (i ? ", " : "") + w[i];
  return s;
}

// ---------------------------------------------------------------------------------------------
// MAT writing

}  // namespace

// ---------------------------------------------------------------------------------------------
// Records

TimeRecord read_time_record_mat(const fs::path& path) {
  MatReader in(path);
  TimeRecord rec;
  rec.fs_hz = *in.scalar("fs", true);
  if (auto p = in.scalar("period", false)) {
    if (*p < 0 || *p != std::floor(*p))
      fail(path, "variable 'period': expected a whole number of samples ≥ 0");
    rec.period = static_cast<Index>(*p);
  }
  rec.u = in.matrix("u", true);
  rec.y = in.matrix("y", true);
  rec.r = in.matrix("r", rec.period > 0);
  rec.z = in.matrix("z", false);
  rec.d = in.matrix("d", false);
  rec.u_channels = channels_from(in.names("u_names"), "u", rec.u.cols(), "u");
  rec.y_channels = channels_from(in.names("y_names"), "y", rec.y.cols(), "y");
  rec.z_channels = channels_from(in.names("z_names"), "z", rec.z.cols(), "z");
  rec.d_channels = channels_from(in.names("d_names"), "d", rec.d.cols(), "d");
  const auto check_names = [&](const char* n, const std::vector<Channel>& c, const Matrix& m) {
    if (static_cast<Index>(c.size()) != m.cols())
      fail(path, std::string("variable '") + n + "_names': expected " + std::to_string(m.cols()) +
                     " names (one per column of " + n + "), got " + std::to_string(c.size()));
  };
  check_names("u", rec.u_channels, rec.u);
  check_names("y", rec.y_channels, rec.y);
  check_names("z", rec.z_channels, rec.z);
  check_names("d", rec.d_channels, rec.d);
  // The references' names: optional (none for the usual single r).
  for (const std::string& name : in.names("r_names")) rec.r_channels.push_back({name, "r"});
  if (!rec.r_channels.empty()) check_names("r", rec.r_channels, rec.r);
  if (VarPtr e = in.get("excited", false)) {
    if (e->class_type == MAT_C_CHAR) {
      rec.excited = resolve_excited(path, rec, to_string_var(path, "excited", e.get()));
    } else {
      const Matrix m = to_matrix(path, "excited", e.get());
      if (m.size() != 1) fail(path, "variable 'excited': expected a scalar index or a name");
      rec.excited = resolve_excited(path, rec, format_number(m(0, 0), kExactDigits));
    }
  }
  if (VarPtr pv = in.get("position", false)) {
    // 1 × 2 (or 2 × 1): where the POI and the hood sit; N × 2: where they are at every sample
    // of a moving record.
    const Matrix m = to_matrix(path, "position", pv.get());
    if (m.size() == 2 && (m.rows() == 1 || m.cols() == 1))
      rec.position = std::array<double, 2>{m(0), m(1)};
    else if (m.cols() == 2 && m.rows() == rec.u.rows() && m.rows() > 1)
      rec.positions = m;
    else
      fail(path, "variable 'position': expected 1 × 2 (x, y in m) or " +
                     std::to_string(rec.u.rows()) + " × 2 (one row per sample of u, a moving " +
                     "record), got " + shape_string(m.rows(), m.cols()));
  }
  for (const char* g : {"y", "z"}) {
    const std::string var = std::string(g) + "_kind";
    VarPtr k = in.get(var, false);
    if (!k) continue;
    const std::vector<std::string> words =
        k->class_type == MAT_C_CHAR ? std::vector<std::string>{to_string_var(path, var, k.get())}
                                    : to_names(path, var, k.get());
    const Matrix& sig = g[0] == 'y' ? rec.y : rec.z;
    (g[0] == 'y' ? rec.y_kinds : rec.z_kinds) =
        parse_kinds(path, words, sig.cols(), "variable '" + var + "'");
  }
  if (VarPtr k = in.get("input_kind", false)) {
    try {
      rec.input_kind =
          parse_input_kind(to_string_var(path, "input_kind", k.get()), "variable 'input_kind'");
    } catch (const InvalidArgument& e) {
      if (std::string(e.what()).rfind(path.string(), 0) == 0) throw;
      fail(path, e.what());
    }
  }
  if (rec.u.rows() == 0) fail(path, "variable 'u': no samples");
  finish_record(path, rec);
  rec.source = path.string();
  return rec;
}

TimeRecord read_time_record_csv(const fs::path& path) {
  std::istringstream in(read_file(path));
  TimeRecord rec;
  std::string line, excited, y_kind, z_kind, input_kind;
  std::vector<std::string> cols;
  bool have_fs = false;
  Index lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    if (line[0] == '#') {
      const auto eq = line.find('=');
      if (eq == std::string::npos) continue;
      auto trim = [](std::string s) {
        s.erase(0, s.find_first_not_of(" \t#"));
        s.erase(s.find_last_not_of(" \t") + 1);
        return s;
      };
      const std::string key = trim(line.substr(0, eq)), val = trim(line.substr(eq + 1));
      try {
        if (key == "fs_hz") {
          rec.fs_hz = std::stod(val);
          have_fs = true;
        } else if (key == "period")
          rec.period = static_cast<Index>(std::stoll(val));
        else if (key == "excited")
          excited = val;
        else if (key == "y_kind")
          y_kind = val;
        else if (key == "z_kind")
          z_kind = val;
        else if (key == "input_kind")
          input_kind = val;
        else if (key == "position") {
          const auto comma = val.find(',');
          if (comma == std::string::npos) throw std::invalid_argument("position");
          std::size_t u1 = 0, u2 = 0;
          const std::string a = val.substr(0, comma), b = val.substr(comma + 1);
          const double x = std::stod(a, &u1), y = std::stod(b, &u2);
          if (a.find_first_not_of(" \t", u1) != std::string::npos ||
              b.find_first_not_of(" \t", u2) != std::string::npos)
            throw std::invalid_argument("position");
          rec.position = std::array<double, 2>{x, y};
        }
      } catch (const std::exception&) {
        fail(path, "line " + std::to_string(lineno) + ": cannot read the value of '" + key + "'");
      }
      continue;
    }
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) {
      c.erase(0, c.find_first_not_of(" \t"));
      c.erase(c.find_last_not_of(" \t") + 1);
      cols.push_back(c);
    }
    break;
  }
  if (!have_fs) fail(path, "missing header line '# fs_hz = …'");
  if (cols.empty()) fail(path, "missing the column-name row");
  // Column roles.
  struct Col {
    char group;
    std::string name;
  };
  std::vector<Col> roles;
  for (const auto& c : cols) {
    // The excitation: one plain column `r`, or one `r:<name>` per reference.
    if (c == "r") {
      roles.push_back({'R', "r"});
      continue;
    }
    // The position of a moving record, one column per coordinate.
    if (c == "position:x" || c == "position:y") {
      roles.push_back({c.back() == 'x' ? 'X' : 'Y', c});
      continue;
    }
    const auto colon = c.find(':');
    if (colon != 1 || std::string("udyzr").find(c[0]) == std::string::npos)
      fail(path, "column '" + c +
                     "': expected 'r', 'position:x', 'position:y' or '<group>:<name>' with group "
                     "u, d, y, z or r");
    roles.push_back({c[0], c.substr(2)});
  }
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::vector<double> row;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) {
      char* end = nullptr;
      const double v = std::strtod(c.c_str(), &end);
      if (end == c.c_str())
        fail(path, "line " + std::to_string(lineno) + ": '" + c + "' is not a number");
      if (!std::isfinite(v))
        fail(path, "line " + std::to_string(lineno) + ", column '" +
                       cols[row.size() < cols.size() ? row.size() : 0] +
                       "': not finite (NaN or Inf)");
      row.push_back(v);
    }
    if (row.size() != cols.size())
      fail(path, "line " + std::to_string(lineno) + ": expected " + std::to_string(cols.size()) +
                     " values, got " + std::to_string(row.size()));
    rows.push_back(std::move(row));
  }
  const Index N = static_cast<Index>(rows.size());
  if (N == 0) fail(path, "no samples");
  auto count = [&](char g) {
    return static_cast<Index>(
        std::count_if(roles.begin(), roles.end(), [g](const Col& c) { return c.group == g; }));
  };
  if (count('R') > 1) fail(path, "column 'r': appears more than once");
  if (count('R') && count('r'))
    fail(path,
         "column 'r' and columns 'r:<name>': one plain excitation column or one named column "
         "per reference, not both");
  if (count('X') > 1 || count('Y') > 1) fail(path, "column 'position:x' or 'position:y': twice");
  if (count('X') != count('Y'))
    fail(path, "columns 'position:x' and 'position:y': a moving record needs both");
  if (count('X') && rec.position)
    fail(path,
         "'# position' and the columns 'position:x', 'position:y': a record is at one "
         "position or moving, not both");
  rec.positions.resize(count('X') ? N : 0, count('X') ? 2 : 0);
  if (count('u') == 0) fail(path, "missing variable 'u' (no column u:<name>)");
  if (count('y') == 0) fail(path, "missing variable 'y' (no column y:<name>)");
  const Index nr = count('R') + count('r');
  if (rec.period > 0 && nr == 0)
    fail(path, "missing variable 'r' (the excitation of a periodic record)");
  rec.r.resize(nr ? N : 0, nr);
  rec.u.resize(N, count('u'));
  rec.d.resize(count('d') ? N : 0, count('d'));
  rec.y.resize(N, count('y'));
  rec.z.resize(count('z') ? N : 0, count('z'));
  Index iu = 0, id = 0, iy = 0, iz = 0, ir = 0;
  for (size_t c = 0; c < roles.size(); ++c) {
    Matrix* M = nullptr;
    Index j = 0;
    switch (roles[c].group) {
      case 'R':
        M = &rec.r;
        j = 0;
        break;
      case 'r':
        M = &rec.r;
        j = ir++;
        rec.r_channels.push_back({roles[c].name, "r"});
        break;
      case 'u':
        M = &rec.u;
        j = iu++;
        rec.u_channels.push_back({roles[c].name, "u"});
        break;
      case 'd':
        M = &rec.d;
        j = id++;
        rec.d_channels.push_back({roles[c].name, "d"});
        break;
      case 'y':
        M = &rec.y;
        j = iy++;
        rec.y_channels.push_back({roles[c].name, "y"});
        break;
      case 'z':
        M = &rec.z;
        j = iz++;
        rec.z_channels.push_back({roles[c].name, "z"});
        break;
      case 'X':
      case 'Y':
        M = &rec.positions;
        j = roles[c].group == 'X' ? 0 : 1;
        break;
    }
    for (Index n = 0; n < N; ++n) (*M)(n, j) = rows[static_cast<size_t>(n)][c];
  }
  if (!excited.empty()) rec.excited = resolve_excited(path, rec, excited);
  if (!y_kind.empty())
    rec.y_kinds = parse_kinds(path, split_list(y_kind), rec.y.cols(), "'# y_kind'");
  if (!z_kind.empty())
    rec.z_kinds = parse_kinds(path, split_list(z_kind), rec.z.cols(), "'# z_kind'");
  if (!input_kind.empty()) rec.input_kind = input_kind_of(path, input_kind, "'# input_kind'");
  finish_record(path, rec);
  rec.source = path.string();
  return rec;
}

TimeRecord read_time_record(const fs::path& path) {
  require_readable_file(path);  // before the extension: a directory is named as one
  const std::string e = lower_ext(path);
  if (e == ".mat") return read_time_record_mat(path);
  if (e == ".csv") return read_time_record_csv(path);
  fail(path, "unknown record format (expected .mat or .csv)");
}

void write_time_record_mat(const fs::path& path, const TimeRecord& rec, MatVersion version) {
  rec.validate();
  write_file_atomic_with(path, [&](const fs::path& tmp) {
    MatWriter w(tmp, version);
    w.scalar("fs", rec.fs_hz);
    w.scalar("period", static_cast<double>(rec.period));
    const auto u = labels_or_default(rec.u_channels, "u", rec.u.cols());
    const auto d = labels_or_default(rec.d_channels, "d", rec.d.cols());
    if (rec.excited) {
      const Index e = *rec.excited;
      w.string("excited", e < rec.u.cols() ? u[static_cast<size_t>(e)].name
                                           : d[static_cast<size_t>(e - rec.u.cols())].name);
    }
    if (rec.position)
      w.matrix("position", Matrix(Eigen::RowVector2d((*rec.position)[0], (*rec.position)[1])));
    if (rec.positions.size()) w.matrix("position", rec.positions);
    if (rec.r.size()) w.matrix("r", rec.r);
    if (!rec.r_channels.empty()) w.names("r_names", names_of(rec.r_channels));
    w.matrix("u", rec.u);
    w.matrix("y", rec.y);
    w.names("u_names", names_of(u));
    w.names("y_names", names_of(labels_or_default(rec.y_channels, "y", rec.y.cols())));
    if (rec.z.size()) {
      w.matrix("z", rec.z);
      w.names("z_names", names_of(labels_or_default(rec.z_channels, "z", rec.z.cols())));
    }
    if (rec.d.size()) {
      w.matrix("d", rec.d);
      w.names("d_names", names_of(d));
    }
    if (!all_displacement(rec.y_kinds)) w.names("y_kind", kind_words(rec.y_kinds));
    if (!all_displacement(rec.z_kinds)) w.names("z_kind", kind_words(rec.z_kinds));
    if (rec.input_kind != InputKind::kZeroOrderHold)
      w.string("input_kind", input_kind_name(rec.input_kind));
  });
}

void write_time_record_csv(const fs::path& path, const TimeRecord& rec) {
  rec.validate();
  std::ostringstream os;
  os.precision(kExactDigits);
  os << "# poise time record\n# fs_hz = " << format_number(rec.fs_hz, kExactDigits)
     << "\n# period = " << rec.period << "\n";
  const auto u = labels_or_default(rec.u_channels, "u", rec.u.cols());
  const auto d = labels_or_default(rec.d_channels, "d", rec.d.cols());
  const auto y = labels_or_default(rec.y_channels, "y", rec.y.cols());
  const auto z = labels_or_default(rec.z_channels, "z", rec.z.cols());
  if (rec.excited) {
    const Index e = *rec.excited;
    os << "# excited = "
       << (e < rec.u.cols() ? u[static_cast<size_t>(e)].name
                            : d[static_cast<size_t>(e - rec.u.cols())].name)
       << "\n";
  }
  if (rec.position)
    os << "# position = " << format_number((*rec.position)[0], kExactDigits) << ", "
       << format_number((*rec.position)[1], kExactDigits) << "\n";
  if (!all_displacement(rec.y_kinds))
    os << "# y_kind = " << join_words(kind_words(rec.y_kinds)) << "\n";
  if (!all_displacement(rec.z_kinds))
    os << "# z_kind = " << join_words(kind_words(rec.z_kinds)) << "\n";
  if (rec.input_kind != InputKind::kZeroOrderHold)
    os << "# input_kind = " << input_kind_name(rec.input_kind) << "\n";
  std::vector<std::string> head;
  std::vector<std::pair<const Matrix*, Index>> src;
  // One plain `r`, or (several references, or named ones) one `r:<name>` per column.
  if (rec.r.size() && rec.r.cols() == 1 && rec.r_channels.empty()) {
    head.push_back("r");
    src.push_back({&rec.r, 0});
  } else if (rec.r.size()) {
    const auto r = labels_or_default(rec.r_channels, "r", rec.r.cols());
    for (Index j = 0; j < rec.r.cols(); ++j) {
      head.push_back("r:" + r[static_cast<size_t>(j)].name);
      src.push_back({&rec.r, j});
    }
  }
  for (Index j = 0; j < rec.u.cols(); ++j) {
    head.push_back("u:" + u[static_cast<size_t>(j)].name);
    src.push_back({&rec.u, j});
  }
  for (Index j = 0; j < rec.d.cols(); ++j) {
    head.push_back("d:" + d[static_cast<size_t>(j)].name);
    src.push_back({&rec.d, j});
  }
  for (Index j = 0; j < rec.y.cols(); ++j) {
    head.push_back("y:" + y[static_cast<size_t>(j)].name);
    src.push_back({&rec.y, j});
  }
  for (Index j = 0; j < rec.z.cols(); ++j) {
    head.push_back("z:" + z[static_cast<size_t>(j)].name);
    src.push_back({&rec.z, j});
  }
  for (Index j = 0; j < rec.positions.cols(); ++j) {
    head.push_back(j == 0 ? "position:x" : "position:y");
    src.push_back({&rec.positions, j});
  }
  for (size_t i = 0; i < head.size(); ++i) os << (i ? "," : "") << head[i];
  os << "\n";
  for (Index n = 0; n < rec.num_samples(); ++n) {
    for (size_t i = 0; i < src.size(); ++i)
      os << (i ? "," : "") << (*src[i].first)(n, src[i].second);
    os << "\n";
  }
  write_file_atomic(path, os.str());
}

void write_time_record(const fs::path& path, const TimeRecord& rec) {
  const std::string e = lower_ext(path);
  if (e == ".mat") return write_time_record_mat(path, rec);
  if (e == ".csv") return write_time_record_csv(path, rec);
  throw InvalidArgument(path.string() + ": unknown record format (expected .mat or .csv)");
}

// ---------------------------------------------------------------------------------------------
// FRF

// output_noise_std (p entries, finite, ≥ 0) and output_noise_band_hz (2 entries, finite) as read
// from a file, either may be absent (older files): checked here for both formats.
void check_output_noise(const fs::path& path, const FrfEstimate& est) {
  const Index p = est.frf.num_outputs();
  if (est.output_noise_std.size() && est.output_noise_std.size() != p)
    fail(path, "'output_noise_std': expected " + std::to_string(p) +
                   " entries (one per output), got " + std::to_string(est.output_noise_std.size()));
  if (!est.output_noise_std.allFinite() || (est.output_noise_std.array() < 0.0).any())
    fail(path, "'output_noise_std': expected finite values ≥ 0");
  if (est.noise_band_hz.size() && (est.noise_band_hz.size() != 2 || !est.noise_band_hz.allFinite()))
    fail(path, "'output_noise_band_hz': expected 2 finite frequencies, got " +
                   std::to_string(est.noise_band_hz.size()) + " entries");
}

namespace {

// The response of every FRF file: displacement per force (the records' units, SI in poise).
constexpr const char* kFrfUnit = "m/N";

// What each output measured (output_kinds, or displacements when the estimate does not say).
std::vector<OutputKind> measured_kinds(const FrfEstimate& est) {
  if (!est.output_kinds.empty()) return est.output_kinds;
  return std::vector<OutputKind>(static_cast<size_t>(est.frf.num_outputs()),
                                 OutputKind::kDisplacement);
}

// The kinds, unit, input kind and variance source a file carries (all optional).
void read_frf_kinds(const fs::path& path, FrfEstimate& est, const std::optional<std::string>& unit,
                    const std::vector<std::string>& kinds,
                    const std::optional<std::string>& input_kind,
                    const std::optional<std::string>& variance_source) {
  if (unit && *unit != kFrfUnit)
    fail(path, "'unit': expected \"" + std::string(kFrfUnit) +
                   "\" (displacement per force), got \"" + *unit +
                   "\"; an FRF of velocities or accelerations is converted on reading with "
                   "--output-kind (docs/formats.md)");
  if (!kinds.empty()) {
    est.output_kinds = parse_kinds(path, kinds, est.frf.num_outputs(), "'output_kinds'");
    if (est.output_kinds.size() != static_cast<size_t>(est.frf.num_outputs()))
      fail(path, "'output_kinds': expected " + std::to_string(est.frf.num_outputs()) +
                     " entries (one per output)");
  }
  if (input_kind) est.input_kind = input_kind_of(path, *input_kind, "'input_kind'");
  if (variance_source) {
    try {
      est.variance_source = parse_frf_variance_source(*variance_source, "'variance_source'");
    } catch (const InvalidArgument& e) {
      fail(path, e.what());
    }
  } else {
    est.variance_source =
        est.frf.has_covariance() ? FrfVarianceSource::kPeriods : FrfVarianceSource::kNone;
  }
}

}  // namespace

void save_frf_json(const fs::path& path, const FrfEstimate& est) {
  const FrfData& f = est.frf;
  json j;
  j["format"] = "poise.frf";
  j["version"] = 1;
  j["fs_hz"] = est.fs_hz;
  j["periods"] = est.periods;
  j["level"] = est.level;
  j["radius_factor"] = est.radius_factor;
  j["inputs"] = channels_json(f.inputs());
  j["outputs"] = channels_json(f.outputs());
  j["freq_hz"] = std::vector<double>(f.freq_hz().data(), f.freq_hz().data() + f.num_frequencies());
  json resp = json::array(), bound = json::array(), cov = json::array();
  for (Index k = 0; k < f.num_frequencies(); ++k) {
    json g = json::array();
    for (Index i = 0; i < f.num_outputs(); ++i) {
      json row = json::array();
      for (Index m = 0; m < f.num_inputs(); ++m)
        row.push_back({f.at(k)(i, m).real(), f.at(k)(i, m).imag()});
      g.push_back(row);
    }
    resp.push_back(g);
    if (f.has_covariance()) {
      bound.push_back(matrix_json(est.bound(k)));
      cov.push_back({{"re", matrix_json(f.covariance(k).real())},
                     {"im", matrix_json(f.covariance(k).imag())}});
    }
  }
  j["response"] = resp;
  if (f.has_covariance()) {
    j["bound"] = bound;
    j["covariance"] = cov;
  }
  if (est.noise_level.size()) j["noise_level"] = matrix_json(est.noise_level);
  if (est.output_noise_std.size()) {
    const Vector& sd = est.output_noise_std;
    j["output_noise_std"] = std::vector<double>(sd.data(), sd.data() + sd.size());
    if (est.noise_band_hz.size() == 2)
      j["output_noise_band_hz"] = {est.noise_band_hz(0), est.noise_band_hz(1)};
  }
  j["unit"] = kFrfUnit;
  j["input_kind"] = input_kind_name(est.input_kind);
  j["variance_source"] = frf_variance_source_name(est.variance_source);
  j["output_kinds"] = kind_words(measured_kinds(est));
  j["warnings"] = est.warnings;
  write_file_atomic(path, j.dump(1) + "\n");
}

FrfEstimate load_frf_json(const fs::path& path) {
  const json j = parse_json_file(path);
  try {
    if (j.value("format", "") != "poise.frf") fail(path, "'format': expected \"poise.frf\"");
    FrfEstimate est;
    est.fs_hz = j.value("fs_hz", 0.0);
    est.periods = j.at("periods").get<Index>();
    est.level = j.value("level", 0.95);
    est.radius_factor = j.value("radius_factor", 0.0);
    const auto in = json_channels(path, j.at("inputs"), "inputs");
    const auto out = json_channels(path, j.at("outputs"), "outputs");
    const std::vector<double> fv = j.at("freq_hz").get<std::vector<double>>();
    const Index K = static_cast<Index>(fv.size()), p = static_cast<Index>(out.size()),
                m = static_cast<Index>(in.size());
    const json& resp = j.at("response");
    if (static_cast<Index>(resp.size()) != K)
      fail(path, "'response': expected " + std::to_string(K) + " lines");
    std::vector<CMatrix> G;
    for (Index k = 0; k < K; ++k) {
      CMatrix g(p, m);
      const json& a = resp[static_cast<size_t>(k)];
      if (static_cast<Index>(a.size()) != p)
        fail(path,
             "'response'[" + std::to_string(k) + "]: expected " + std::to_string(p) + " rows");
      for (Index i = 0; i < p; ++i) {
        if (static_cast<Index>(a[static_cast<size_t>(i)].size()) != m)
          fail(path,
               "'response'[" + std::to_string(k) + "]: expected " + std::to_string(m) + " columns");
        for (Index c = 0; c < m; ++c) {
          const json& z = a[static_cast<size_t>(i)][static_cast<size_t>(c)];
          g(i, c) = Complex(z.at(0).get<double>(), z.at(1).get<double>());
        }
      }
      require_finite(path.string() + ": 'response'", g);
      G.push_back(g);
    }
    est.frf = FrfData(Eigen::Map<const Vector>(fv.data(), K), std::move(G), in, out);
    if (j.contains("covariance")) {
      std::vector<CMatrix> C;
      const json& cv = j.at("covariance");
      if (static_cast<Index>(cv.size()) != K)
        fail(path, "'covariance': expected " + std::to_string(K) + " lines");
      for (Index k = 0; k < K; ++k) {
        const Matrix re = json_matrix(path, cv[static_cast<size_t>(k)].at("re"), "covariance.re");
        const Matrix im = json_matrix(path, cv[static_cast<size_t>(k)].at("im"), "covariance.im");
        if (re.rows() != p * m || re.cols() != p * m || im.rows() != p * m || im.cols() != p * m)
          fail(path,
               "'covariance'[" + std::to_string(k) + "]: expected " + shape_string(p * m, p * m));
        CMatrix c(p * m, p * m);
        c.real() = re;
        c.imag() = im;
        C.push_back(c);
      }
      est.frf.set_covariance(std::move(C));
    }
    if (j.contains("noise_level"))
      est.noise_level = json_matrix(path, j.at("noise_level"), "noise_level");
    if (j.contains("output_noise_std")) {
      const auto v = j.at("output_noise_std").get<std::vector<double>>();
      est.output_noise_std = Eigen::Map<const Vector>(v.data(), static_cast<Index>(v.size()));
    }
    if (j.contains("output_noise_band_hz")) {
      const auto v = j.at("output_noise_band_hz").get<std::vector<double>>();
      est.noise_band_hz = Eigen::Map<const Vector>(v.data(), static_cast<Index>(v.size()));
    }
    check_output_noise(path, est);
    if (j.contains("warnings")) est.warnings = j.at("warnings").get<std::vector<std::string>>();
    const auto opt_string = [&](const char* key) -> std::optional<std::string> {
      if (!j.contains(key)) return std::nullopt;
      return j.at(key).get<std::string>();
    };
    read_frf_kinds(path, est, opt_string("unit"),
                   j.contains("output_kinds") ? j.at("output_kinds").get<std::vector<std::string>>()
                                              : std::vector<std::string>{},
                   opt_string("input_kind"), opt_string("variance_source"));
    return est;
  } catch (const json::exception& e) {
    fail(path, std::string("malformed FRF file: ") + e.what());
  }
}

void save_frf_mat(const fs::path& path, const FrfEstimate& est, MatVersion version) {
  const FrfData& f = est.frf;
  const size_t K = static_cast<size_t>(f.num_frequencies()),
               p = static_cast<size_t>(f.num_outputs()), m = static_cast<size_t>(f.num_inputs());
  write_file_atomic_with(path, [&](const fs::path& tmp) {
    MatWriter w(tmp, version);
    w.matrix("freq_hz", f.freq_hz());
    std::vector<double> re(p * m * K), im(p * m * K), b(p * m * K);
    for (size_t k = 0; k < K; ++k) {
      const Matrix bk = f.has_covariance()
                            ? est.bound(static_cast<Index>(k))
                            : Matrix::Zero(static_cast<Index>(p), static_cast<Index>(m));
      for (size_t j = 0; j < m; ++j)
        for (size_t i = 0; i < p; ++i) {
          const size_t idx = i + p * j + p * m * k;
          re[idx] =
              f.at(static_cast<Index>(k))(static_cast<Index>(i), static_cast<Index>(j)).real();
          im[idx] =
              f.at(static_cast<Index>(k))(static_cast<Index>(i), static_cast<Index>(j)).imag();
          b[idx] = bk(static_cast<Index>(i), static_cast<Index>(j));
        }
    }
    w.complex3("G", re, im, p, m, K);
    if (f.has_covariance()) {
      w.array3("bound", b, p, m, K);
      const size_t q = p * m;
      std::vector<double> cr(q * q * K), ci(q * q * K);
      for (size_t k = 0; k < K; ++k)
        for (size_t c = 0; c < q; ++c)
          for (size_t r = 0; r < q; ++r) {
            const Complex v =
                f.covariance(static_cast<Index>(k))(static_cast<Index>(r), static_cast<Index>(c));
            cr[r + q * c + q * q * k] = v.real();
            ci[r + q * c + q * q * k] = v.imag();
          }
      w.complex3("covariance", cr, ci, q, q, K);
    }
    w.scalar("periods", static_cast<double>(est.periods));
    w.scalar("level", est.level);
    w.scalar("radius_factor", est.radius_factor);
    w.scalar("fs", est.fs_hz);
    w.names("input_names", names_of(f.inputs()));
    w.names("input_groups", groups_of(f.inputs()));
    w.names("output_names", names_of(f.outputs()));
    w.names("output_groups", groups_of(f.outputs()));
    if (est.noise_level.size()) w.matrix("noise_level", est.noise_level);
    if (est.output_noise_std.size()) {
      w.matrix("output_noise_std", est.output_noise_std);  // p×1
      if (est.noise_band_hz.size() == 2) w.matrix("output_noise_band_hz", est.noise_band_hz);
    }
    w.string("unit", kFrfUnit);
    w.string("input_kind", input_kind_name(est.input_kind));
    w.string("variance_source", frf_variance_source_name(est.variance_source));
    w.names("output_kinds", kind_words(measured_kinds(est)));
  });
}

FrfEstimate load_frf_mat(const fs::path& path) {
  MatReader in(path);
  FrfEstimate est;
  const Matrix fm = in.matrix("freq_hz", true);
  const Vector freq = fm.reshaped();
  const Index K = freq.size();
  // G's sizes from its header: p × m × K (× 1 when K = 1).
  Index p = 0, m = 0;
  {
    VarPtr g = in.get("G", true);
    const Index k3 = g->rank >= 3 ? static_cast<Index>(g->dims[2]) : 1;
    if (g->rank < 2 || g->rank > 3 || k3 != K)
      fail(path, "variable 'G': expected outputs × inputs × " + std::to_string(K) +
                     " (one p×m matrix per line of freq_hz), got " +
                     (g->rank >= 2 ? std::to_string(g->dims[0]) + "×" + std::to_string(g->dims[1]) +
                                         "×" + std::to_string(k3)
                                   : "rank " + std::to_string(g->rank)));
    p = static_cast<Index>(g->dims[0]);
    m = static_cast<Index>(g->dims[1]);
  }
  // The channels: poise's names and groups, or defaults (u1 … / y1 …) for an FRF measured
  // elsewhere; `poise fit --inputs/--outputs` regroup those (docs/formats.md).
  const auto channels = [&](const char* side, Index n, const char* group) {
    const std::string nv = std::string(side) + "_names", gv = std::string(side) + "_groups";
    const auto names = in.names(nv);
    const auto groups = in.names(gv);
    if (!names.empty() && static_cast<Index>(names.size()) != n)
      fail(path, "variable '" + nv + "': expected " + std::to_string(n) + " names (one per " +
                     (group[0] == 'u' ? "column" : "row") + " of G), got " +
                     std::to_string(names.size()));
    if (!groups.empty() && static_cast<Index>(groups.size()) != n)
      fail(path, "variable '" + gv + "': expected " + std::to_string(n) + " groups (one per " +
                     (group[0] == 'u' ? "column" : "row") + " of G), got " +
                     std::to_string(groups.size()));
    std::vector<Channel> c;
    std::vector<Index> count(256, 0);
    for (Index i = 0; i < n; ++i) {
      const std::string g = groups.empty() ? group : groups[static_cast<size_t>(i)];
      const Index no = ++count[static_cast<unsigned char>(g.empty() ? ' ' : g[0])];
      c.push_back({names.empty() ? g + std::to_string(no) : names[static_cast<size_t>(i)], g});
    }
    return c;
  };
  const bool poise_file = in.get("input_groups", false) != nullptr;
  const std::vector<Channel> ins = channels("input", m, "u"), outs = channels("output", p, "y");
  auto read3c = [&](const std::string& name, Index d0, Index d1, bool complex_ok,
                    bool required) -> std::vector<CMatrix> {
    VarPtr v = in.get(name, required);
    if (!v) return {};
    const Index k3 = v->rank >= 3 ? static_cast<Index>(v->dims[2]) : 1;
    if (v->class_type != MAT_C_DOUBLE || v->data_type != MAT_T_DOUBLE || v->rank < 2 ||
        static_cast<Index>(v->dims[0]) != d0 || static_cast<Index>(v->dims[1]) != d1 || k3 != K)
      fail(path, "variable '" + name + "': expected a double " + std::to_string(d0) + "×" +
                     std::to_string(d1) + "×" + std::to_string(K) + " array, got " +
                     (v->rank >= 2 ? std::to_string(v->dims[0]) + "×" + std::to_string(v->dims[1]) +
                                         "×" + std::to_string(k3)
                                   : "rank " + std::to_string(v->rank)));
    if (v->isComplex && !complex_ok) fail(path, "variable '" + name + "': expected real values");
    std::vector<CMatrix> out;
    const double* re = nullptr;
    const double* im = nullptr;
    if (v->isComplex) {
      auto* z = static_cast<mat_complex_split_t*>(v->data);
      re = static_cast<const double*>(z->Re);
      im = static_cast<const double*>(z->Im);
    } else {
      re = static_cast<const double*>(v->data);
    }
    if (!re && d0 * d1 * K > 0) fail(path, "variable '" + name + "': no data");
    for (Index k = 0; k < K; ++k) {
      CMatrix g(d0, d1);
      for (Index j = 0; j < d1; ++j)
        for (Index i = 0; i < d0; ++i) {
          const size_t idx = static_cast<size_t>(i + d0 * j + d0 * d1 * k);
          g(i, j) = Complex(re[idx], im ? im[idx] : 0.0);
        }
      require_finite(path.string() + ": variable '" + name + "'", g);
      out.push_back(g);
    }
    return out;
  };
  try {
    est.frf = FrfData(freq, read3c("G", p, m, true, true), ins, outs);
  } catch (const InvalidArgument& e) {
    if (std::string(e.what()).rfind(path.string(), 0) == 0) throw;
    fail(path, std::string("variable 'freq_hz': ") + e.what());
  }
  est.level = in.scalar("level", false).value_or(0.95);
  if (!(est.level > 0.0 && est.level < 1.0))
    fail(path, "variable 'level': expected in (0, 1), got " + format_number(est.level));
  est.radius_factor = in.scalar("radius_factor", false).value_or(0.0);
  auto cov = read3c("covariance", p * m, p * m, true, false);
  if (!cov.empty()) {
    est.frf.set_covariance(std::move(cov));
  } else if (auto bound = read3c("bound", p, m, false, false); !bound.empty()) {
    // Bounds alone (an FRF measured elsewhere): a diagonal covariance, σ = bound / factor, with
    // the factor of a known variance when the file gives none, √(−ln(1 − level)).
    if (!(est.radius_factor > 0.0)) est.radius_factor = std::sqrt(-std::log(1.0 - est.level));
    std::vector<CMatrix> c;
    for (const CMatrix& b : bound) {
      if ((b.real().array() < 0.0).any()) fail(path, "variable 'bound': expected radii ≥ 0");
      const Vector var = (b.real() / est.radius_factor).cwiseAbs2().reshaped();
      c.push_back(CMatrix(var.cast<Complex>().asDiagonal()));
    }
    est.frf.set_covariance(std::move(c));
    est.variance_source = FrfVarianceSource::kGiven;
  }
  const std::optional<double> periods = in.scalar("periods", false);
  if (periods && (*periods < 0 || *periods != std::floor(*periods) || *periods > 1e9))
    fail(path, "variable 'periods': expected a whole number ≥ 0");
  est.periods = static_cast<Index>(periods.value_or(0.0));
  est.fs_hz = in.scalar("fs", false).value_or(0.0);
  if (!(est.fs_hz >= 0.0)) fail(path, "variable 'fs': expected a sample rate ≥ 0 (Hz)");
  est.noise_level = in.matrix("noise_level", false);
  est.output_noise_std = in.matrix("output_noise_std", false).reshaped();  // p×1 or 1×p
  est.noise_band_hz = in.matrix("output_noise_band_hz", false).reshaped();
  check_output_noise(path, est);
  const auto opt_string = [&](const char* name) -> std::optional<std::string> {
    VarPtr v = in.get(name, false);
    if (!v) return std::nullopt;
    return to_string_var(path, name, v.get());
  };
  const FrfVarianceSource from_bound = est.variance_source;
  std::optional<std::string> vs = opt_string("variance_source");
  read_frf_kinds(path, est, opt_string("unit"), in.names("output_kinds"), opt_string("input_kind"),
                 vs);
  if (!vs && from_bound == FrfVarianceSource::kGiven) est.variance_source = from_bound;
  if (!vs && !poise_file && est.frf.has_covariance())
    est.variance_source = FrfVarianceSource::kGiven;
  // An FRF measured elsewhere: a measured force unless the file says (the ZOH basis needs fs).
  if (!opt_string("input_kind") && (!poise_file || est.fs_hz <= 0.0))
    est.input_kind = InputKind::kMeasured;
  if (!poise_file) drop_zero_hz_line(est);
  if (est.frf.num_frequencies() == 0) fail(path, "variable 'freq_hz': no line above 0 Hz");
  return est;
}

void save_frf(const fs::path& path, const FrfEstimate& frf) {
  const std::string e = lower_ext(path);
  if (e == ".json") return save_frf_json(path, frf);
  if (e == ".mat") return save_frf_mat(path, frf);
  if (e == ".uff" || e == ".unv") return save_frf_uff(path, frf);
  throw InvalidArgument(path.string() + ": unknown FRF format (expected .json, .mat or .uff)");
}

FrfEstimate load_frf(const fs::path& path) {
  require_readable_file(path);
  const std::string e = lower_ext(path);
  if (e == ".json") return load_frf_json(path);
  if (e == ".mat") return load_frf_mat(path);
  if (e == ".uff" || e == ".unv" || e == ".uf") return load_frf_uff(path);
  fail(path, "unknown FRF format (expected .json, .mat, or .uff/.unv for UFF dataset 58)");
}

// ---------------------------------------------------------------------------------------------
// Models

void save_model_json(const fs::path& path, const StandardPlant& model, const FitReport* report,
                     const OrderSearchResult* order) {
  const StateSpace& s = model.system();
  json j;
  j["format"] = "poise.model";
  j["version"] = 1;
  j["kind"] = "standard_plant";
  j["ts"] = s.ts();
  j["A"] = matrix_json(s.A());
  j["B"] = matrix_json(s.B());
  j["C"] = matrix_json(s.C());
  j["D"] = matrix_json(s.D());
  j["inputs"] = channels_json(s.inputs());
  j["outputs"] = channels_json(s.outputs());
  if (report) {
    json r;
    r["status"] = fit_status_name(report->status);
    r["message"] = report->message;
    r["iterations"] = report->iterations;
    r["reweight_passes"] = report->reweight_passes;
    r["cost"] = report->cost;
    r["initial_cost"] = report->initial_cost;
    r["rigid_rank"] = report->rigid_rank;
    r["rigid_singular_values"] = std::vector<double>(
        report->rigid_singular_values.data(),
        report->rigid_singular_values.data() + report->rigid_singular_values.size());
    const Vector& wsv = report->rigid_whitened_singular_values;
    r["rigid_rank_from_data"] = report->rigid_rank_from_data;
    r["rigid_whitened_singular_values"] = std::vector<double>(wsv.data(), wsv.data() + wsv.size());
    r["rigid_rank_threshold"] = std::isnan(report->rigid_rank_threshold)
                                    ? json(nullptr)
                                    : json(report->rigid_rank_threshold);
    r["rigid_rank_decision"] = report->rigid_rank_decision;
    json modes = json::array();
    for (const auto& md : report->modes)
      modes.push_back(
          {{"freq_hz", md.freq_hz},
           {"damping", md.damping},
           {"freq_std_hz", std::isfinite(md.freq_std_hz) ? json(md.freq_std_hz) : json(nullptr)},
           {"damping_std", std::isfinite(md.damping_std) ? json(md.damping_std) : json(nullptr)},
           {"b", std::vector<double>(md.b.data(), md.b.data() + md.b.size())},
           {"c", std::vector<double>(md.c.data(), md.c.data() + md.c.size())}});
    r["modes"] = modes;
    r["warnings"] = report->warnings;
    if (report->fraction_within_bound.size()) {
      r["overall_fraction_within_bound"] = report->overall_fraction_within_bound;
      r["fraction_within_bound"] = matrix_json(report->fraction_within_bound);
      r["max_error_to_bound"] = matrix_json(report->max_error_to_bound);
    }
    r["rms_relative_error"] = matrix_json(report->rms_relative_error);
    r["residual_peaks_hz"] =
        std::vector<double>(report->residual_peaks_hz.data(),
                            report->residual_peaks_hz.data() + report->residual_peaks_hz.size());
    if (report->sensor_noise_m.size())
      r["sensor_noise_m"] =
          std::vector<double>(report->sensor_noise_m.data(),
                              report->sensor_noise_m.data() + report->sensor_noise_m.size());
    j["fit"] = r;
  }
  if (order) j["order_search"] = order_search_json(*order);
  write_file_atomic(path, j.dump(1) + "\n");
}

StandardPlant load_model_json(const fs::path& path) {
  const json j = parse_json_file(path);
  try {
    if (j.value("format", "") != "poise.model") fail(path, "'format': expected \"poise.model\"");
    const Matrix A = json_matrix(path, j.at("A"), "A");
    Matrix B = json_matrix(path, j.at("B"), "B");
    Matrix C = json_matrix(path, j.at("C"), "C");
    const Matrix D = json_matrix(path, j.at("D"), "D");
    const auto in = json_channels(path, j.at("inputs"), "inputs");
    const auto out = json_channels(path, j.at("outputs"), "outputs");
    // A model without states stores B and C as empty arrays: give them their shapes.
    if (A.rows() == 0) {
      B.resize(0, D.cols());
      C.resize(D.rows(), 0);
    }
    try {
      return StandardPlant(StateSpace(A, B, C, D, j.value("ts", 0.0), in, out));
    } catch (const InvalidArgument& e) {
      fail(path, e.what());
    }
  } catch (const json::exception& e) {
    fail(path, std::string("malformed model file: ") + e.what());
  }
}

void save_model_mat(const fs::path& path, const StandardPlant& model, const FitReport* report,
                    MatVersion version) {
  const StateSpace& s = model.system();
  write_file_atomic_with(path, [&](const fs::path& tmp) {
    MatWriter w(tmp, version);
    write_state_space(w, s);
    if (report) {
      Vector f(static_cast<Index>(report->modes.size())), z(f.size());
      for (Index i = 0; i < f.size(); ++i) {
        f(i) = report->modes[static_cast<size_t>(i)].freq_hz;
        z(i) = report->modes[static_cast<size_t>(i)].damping;
      }
      w.matrix("mode_freq_hz", f);
      w.matrix("mode_damping", z);
      if (report->fraction_within_bound.size())
        w.matrix("fraction_within_bound", report->fraction_within_bound);
      w.matrix("rms_relative_error", report->rms_relative_error);
      w.string("fit_status", fit_status_name(report->status));
      if (report->sensor_noise_m.size()) w.matrix("sensor_noise_m", report->sensor_noise_m);
    }
  });
}

StandardPlant load_model_mat(const fs::path& path) {
  MatReader r(path);
  const Matrix A = r.matrix("A", true);
  Matrix B = r.matrix("B", true), C = r.matrix("C", true);
  const Matrix D = r.matrix("D", true);
  std::optional<double> ts = r.scalar("Ts", false);
  if (!ts) ts = r.scalar("ts", false);
  if (A.rows() == 0) {
    B.resize(0, D.cols());
    C.resize(D.rows(), 0);
  }
  const auto channels = [&](const char* side, Index n) {
    const std::string names_var = std::string(side) + "_names",
                      groups_var = std::string(side) + "_groups";
    const auto names = r.names(names_var);
    const auto groups = r.names(groups_var);
    if (groups.empty())
      fail(path, "missing variable '" + groups_var +
                     "' (a cell array of 'u'/'d' or 'y'/'z', one per " +
                     (std::string(side) == "input" ? "column of B" : "row of C") + ")");
    if (static_cast<Index>(groups.size()) != n)
      fail(path, "variable '" + groups_var + "': expected " + std::to_string(n) + " entries, got " +
                     std::to_string(groups.size()));
    if (!names.empty() && names.size() != groups.size())
      fail(path, "variable '" + names_var + "': expected " + std::to_string(n) + " entries, got " +
                     std::to_string(names.size()));
    std::vector<Channel> c;
    for (size_t i = 0; i < groups.size(); ++i)
      c.push_back({names.empty() ? groups[i] + std::to_string(i + 1) : names[i], groups[i]});
    return c;
  };
  const auto in = channels("input", D.cols());
  const auto out = channels("output", D.rows());
  try {
    return StandardPlant(StateSpace(A, B, C, D, ts.value_or(0.0), in, out));
  } catch (const InvalidArgument& e) {
    fail(path, e.what());
  }
}

Vector load_model_sensor_noise(const fs::path& path) {
  const std::string e = lower_ext(path);
  Matrix m;
  if (e == ".json") {
    const json j = parse_json_file(path);
    if (!j.contains("fit") || !j["fit"].is_object() || !j["fit"].contains("sensor_noise_m"))
      return Vector();
    const json& v = j["fit"]["sensor_noise_m"];
    if (!v.is_array()) fail(path, "'fit.sensor_noise_m': expected an array of σ (m)");
    m.resize(static_cast<Index>(v.size()), 1);
    for (size_t i = 0; i < v.size(); ++i) {
      if (!v[i].is_number()) fail(path, "'fit.sensor_noise_m': expected numbers");
      m(static_cast<Index>(i), 0) = v[i].get<double>();
    }
  } else if (e == ".mat") {
    MatReader r(path);
    m = r.matrix("sensor_noise_m", false);
  } else {
    return Vector();
  }
  const Vector s = m.reshaped();
  for (Index i = 0; i < s.size(); ++i)
    if (!std::isfinite(s(i)) || s(i) <= 0)
      fail(path, "sensor_noise_m: entry " + std::to_string(i) + " is not a σ > 0");
  return s;
}

StandardPlant load_model(const fs::path& path) {
  require_readable_file(path);
  const std::string e = lower_ext(path);
  if (e == ".json") return load_model_json(path);
  if (e == ".mat") return load_model_mat(path);
  throw InvalidArgument(path.string() + ": unknown model format (expected .json or .mat)");
}

void save_model(const fs::path& path, const StandardPlant& model, const FitReport* report,
                const OrderSearchResult* order) {
  const std::string e = lower_ext(path);
  if (e == ".json") return save_model_json(path, model, report, order);
  if (e == ".mat") return save_model_mat(path, model, report);
  throw InvalidArgument(path.string() + ": unknown model format (expected .json or .mat)");
}

}  // namespace poise
