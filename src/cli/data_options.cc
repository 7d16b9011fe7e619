// The options of the commands that read a user's data (see data_options.h).
#include "data_options.h"

#include <sstream>

#include "command.h"
#include "poise/core/error.h"
#include "poise/core/format.h"
#include "poise/io/records.h"

namespace poise::cli {
namespace {

std::vector<std::string> split_commas(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string w;
  while (std::getline(ss, w, ',')) {
    w.erase(0, w.find_first_not_of(" \t"));
    w.erase(w.find_last_not_of(" \t") + 1);
    out.push_back(w);
  }
  return out;
}

std::string kinds_text(const std::vector<OutputKind>& k) {
  std::string s;
  for (size_t i = 0; i < k.size(); ++i) s += (i ? "," : "") + std::string(output_kind_name(k[i]));
  return s;
}

// @p kinds for @p n outputs: one for all, or one each; throws UsageError naming the option.
std::vector<OutputKind> expand(const std::vector<OutputKind>& kinds, size_t n,
                               const std::string& where) {
  if (kinds.size() == 1) return std::vector<OutputKind>(n, kinds.front());
  if (kinds.size() != n)
    throw InvalidArgument(where + ": --output-kind gives " + std::to_string(kinds.size()) +
                          " kinds, the data have " + std::to_string(n) +
                          " outputs ([y; z]): give one for all or one per output");
  return kinds;
}

// The groups of --inputs / --outputs for @p n channels: each of @p a or @p b.
std::vector<std::string> groups_option(const std::string& text, size_t n, const char* option,
                                       const char* a, const char* b, const std::string& file) {
  std::vector<std::string> g = split_commas(text);
  for (const std::string& w : g)
    if (w != a && w != b)
      throw UsageError(std::string(option) + " '" + text +
                       "': expected a comma-separated list of " + a + " and " + b);
  if (g.size() != n)
    throw InvalidArgument(file + ": " + option + " names " + std::to_string(g.size()) +
                          " channels, the FRF has " + std::to_string(n));
  return g;
}

}  // namespace

const char* const kOutputKindHelp =
    "What the outputs [y; z] measure in files that do not say: displacement, velocity or "
    "acceleration, one for all or one per output (comma-separated); the FRF and the models are "
    "then in displacement per force (docs/formats.md)";

std::vector<OutputKind> parse_output_kind_option(const std::string& text) {
  std::vector<OutputKind> out;
  if (text.empty()) return out;
  for (const std::string& w : split_commas(text)) {
    try {
      out.push_back(parse_output_kind(w, "--output-kind"));
    } catch (const InvalidArgument& e) {
      throw UsageError(e.what());
    }
  }
  return out;
}

std::vector<TimeRecord> read_records(const std::vector<std::string>& files,
                                     const std::vector<OutputKind>& kinds) {
  std::vector<TimeRecord> out;
  for (const std::string& f : files) {
    TimeRecord r = read_time_record(f);
    if (!kinds.empty()) {
      const size_t ny = static_cast<size_t>(r.y.cols()), nz = static_cast<size_t>(r.z.cols());
      const std::vector<OutputKind> k = expand(kinds, ny + nz, f);
      const std::vector<OutputKind> ky(k.begin(), k.begin() + static_cast<long>(ny)),
          kz(k.begin() + static_cast<long>(ny), k.end());
      if (!r.y_kinds.empty() || !r.z_kinds.empty()) {
        std::vector<OutputKind> have =
            r.y_kinds.empty() ? std::vector<OutputKind>(ny, OutputKind::kDisplacement) : r.y_kinds;
        const std::vector<OutputKind> hz =
            r.z_kinds.empty() ? std::vector<OutputKind>(nz, OutputKind::kDisplacement) : r.z_kinds;
        have.insert(have.end(), hz.begin(), hz.end());
        if (have != k)
          throw InvalidArgument(f + ": the file says its outputs measure " + kinds_text(have) +
                                ", --output-kind says " + kinds_text(k));
      }
      r.y_kinds = ky;
      r.z_kinds = kz;
    }
    out.push_back(std::move(r));
  }
  return out;
}

FrfEstimate load_frf_to_fit(const std::string& path, const std::string& inputs,
                            const std::string& outputs, const std::vector<OutputKind>& kinds) {
  FrfEstimate est = load_frf(path);
  const FrfData& f = est.frf;
  const size_t p = static_cast<size_t>(f.num_outputs()), m = static_cast<size_t>(f.num_inputs());
  if (!kinds.empty()) {
    const std::vector<OutputKind> k = expand(kinds, p, path);
    if (!est.output_kinds.empty()) {
      if (est.output_kinds != k)
        throw InvalidArgument(
            path + ": the file says its outputs measured " + kinds_text(est.output_kinds) +
            " (and holds displacement per force), --output-kind says " + kinds_text(k));
    } else {
      try {
        to_displacement(est, k);
      } catch (const InvalidArgument& e) {
        throw InvalidArgument(path + ": " + e.what());
      }
    }
  }
  if (inputs.empty() && outputs.empty()) return est;
  // Regroup: new groups, default names renamed with them, then u before d and y before z.
  const auto regroup = [](const std::vector<Channel>& ch, const std::vector<std::string>& g,
                          const char* first, std::vector<Index>& order) {
    std::vector<Channel> out = ch;
    std::vector<Index> count(2, 0);
    for (size_t i = 0; i < ch.size(); ++i) {
      const bool is_first = g[i] == first;
      const std::string old_default = ch[i].group + std::to_string(i + 1);
      out[i].group = g[i];
      // Names that were defaults (u3, y2, …) follow the new group: d1, z1, …
      bool was_default =
          ch[i].name.rfind(ch[i].group, 0) == 0 &&
          ch[i].name.find_first_not_of("0123456789", ch[i].group.size()) == std::string::npos &&
          ch[i].name.size() > ch[i].group.size();
      if (was_default) out[i].name = g[i] + std::to_string(++count[is_first ? 0 : 1]);
    }
    order.clear();
    for (int pass = 0; pass < 2; ++pass)
      for (size_t i = 0; i < ch.size(); ++i)
        if ((g[i] == first) == (pass == 0)) order.push_back(static_cast<Index>(i));
    return out;
  };
  std::vector<std::string> gi, go;
  for (const Channel& c : f.inputs()) gi.push_back(c.group);
  for (const Channel& c : f.outputs()) go.push_back(c.group);
  if (!inputs.empty()) gi = groups_option(inputs, m, "--inputs", "u", "d", path);
  if (!outputs.empty()) go = groups_option(outputs, p, "--outputs", "y", "z", path);
  std::vector<Index> in_order, out_order;
  const std::vector<Channel> ins = regroup(f.inputs(), gi, "u", in_order);
  const std::vector<Channel> outs = regroup(f.outputs(), go, "y", out_order);
  FrfData relabeled(f.freq_hz(), f.response(), ins, outs);
  if (f.has_covariance()) relabeled.set_covariance(f.covariance());
  est.frf = relabeled.subset(in_order, out_order);
  const auto reorder = [&](const Vector& v) {
    if (v.size() != static_cast<Index>(p)) return v;
    Vector r(v.size());
    for (size_t i = 0; i < p; ++i) r(static_cast<Index>(i)) = v(out_order[i]);
    return r;
  };
  est.output_noise_std = reorder(est.output_noise_std);
  if (est.noise_level.rows() == static_cast<Index>(p) &&
      est.noise_level.cols() == static_cast<Index>(m)) {
    Matrix nl(p, m);
    for (size_t i = 0; i < p; ++i)
      for (size_t j = 0; j < m; ++j)
        nl(static_cast<Index>(i), static_cast<Index>(j)) =
            est.noise_level(out_order[i], in_order[j]);
    est.noise_level = nl;
  }
  if (est.output_kinds.size() == p) {
    std::vector<OutputKind> k;
    for (size_t i = 0; i < p; ++i) k.push_back(est.output_kinds[static_cast<size_t>(out_order[i])]);
    est.output_kinds = k;
  }
  return est;
}

std::string basis_line(const FrfEstimate& est, bool sampled_zoh, bool forced) {
  std::ostringstream os;
  if (sampled_zoh)
    os << "fit basis: the ZOH equivalent at " << format_number(est.fs_hz) << " Hz (inputs "
       << (est.input_kind == InputKind::kZeroOrderHold ? "held by the controller" : "measured")
       << ")";
  else
    os << "fit basis: continuous ("
       << (forced                                   ? "--continuous"
           : est.input_kind == InputKind::kMeasured ? "inputs measured"
                                                    : "the FRF has no sample rate")
       << ")";
  return os.str();
}

}  // namespace poise::cli
