// poise's functions for Octave and MATLAB on API-neutral values (value.h): each takes the
// arguments of its .m function (octave/inst/poise_*.m), parses the name/value options the way
// the corresponding `poise` command parses its flags, runs the same library calls as that
// command (src/cli/cmd_*.cc), and returns structs in the layouts of docs/formats.md.
#include <cctype>
#include <cmath>
#include <filesystem>
#include <map>
#include <new>
#include <optional>
#include <set>

#include "convert.h"
#include "poise/core/discretize.h"
#include "poise/core/error.h"
#include "poise/core/format.h"
#include "poise/core/simulate.h"
#include "poise/ident/fit.h"
#include "poise/ident/frf_estimate.h"
#include "poise/ident/model_order.h"
#include "poise/io/auto_output.h"
#include "poise/io/observer_file.h"
#include "poise/io/records.h"
#include "poise/linalg/riccati.h"
#include "poise/observer/observer.h"
#include "poise/pipeline/auto.h"
#include "value.h"

namespace poise::octave {
namespace {

using Args = std::vector<Value>;

// ---------------------------------------------------------------------------------------------
// Arguments

// An option name in lower case: names match without regard to case, as MATLAB's do.
std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// Name/value options after the positional arguments: names are matched without regard to case
// (the help texts write them in lower case); an unknown name is refused with the list of known
// ones.
class Options {
 public:
  Options(const std::string& fn, const Args& args, size_t first,
          std::initializer_list<const char*> known)
      : fn_(fn) {
    for (const char* k : known) known_.insert(k);
    if ((args.size() - first) % 2 != 0)
      throw InvalidArgument(fn + ": expected name/value pairs after the " + std::to_string(first) +
                            " leading argument(s), got an odd count");
    for (size_t i = first; i < args.size(); i += 2) {
      if (args[i].kind != Value::Kind::kChar)
        throw InvalidArgument(fn + ": argument " + std::to_string(i + 1) +
                              ": expected an option name (a string)");
      const std::string name = lower(args[i].text);
      if (!known_.count(name)) {
        std::string list;
        for (const auto& k : known_) list += (list.empty() ? "" : ", ") + k;
        throw InvalidArgument(fn + ": unknown option '" + args[i].text + "'; the options are " +
                              list);
      }
      values_[name] = &args[i + 1];
    }
  }
  const Value* get(const std::string& name) const {
    auto it = values_.find(name);
    return it == values_.end() ? nullptr : it->second;
  }
  std::string what(const std::string& name) const { return fn_ + ": option '" + name + "'"; }
  double number(const std::string& name, double def) const {
    const Value* v = get(name);
    return v ? to_scalar(*v, what(name)) : def;
  }
  Index count(const std::string& name, Index def, Index lo, Index hi) const {
    const Value* v = get(name);
    if (!v) return def;
    const double x = to_scalar(*v, what(name));
    if (x != std::floor(x) || x < static_cast<double>(lo) || x > static_cast<double>(hi))
      throw InvalidArgument(what(name) + ": expected a whole number in " + std::to_string(lo) +
                            " … " + std::to_string(hi) + ", got " + format_number(x, 6));
    return static_cast<Index>(x);
  }
  // 'auto' or a whole number in lo … hi.
  std::optional<Index> auto_or_count(const std::string& name, Index lo, Index hi) const {
    const Value* v = get(name);
    if (!v || (v->kind == Value::Kind::kChar && v->text == "auto")) return std::nullopt;
    if (v->kind == Value::Kind::kChar)
      throw InvalidArgument(what(name) + ": expected 'auto' or a whole number, got '" + v->text +
                            "'");
    return count(name, 0, lo, hi);
  }
  bool flag(const std::string& name) const {
    const Value* v = get(name);
    return v && to_scalar(*v, what(name)) != 0.0;
  }

 private:
  std::string fn_;
  std::set<std::string> known_;
  std::map<std::string, const Value*> values_;
};

// The records of a call: structs (1 × 1 or arrays), cells of them, or file names (a string or
// a cell of strings) read with poise's readers; each named by its file stem, else record_<i>.
std::vector<NamedRecord> collect_records(const std::string& fn, const Args& args, size_t begin,
                                         size_t end) {
  std::vector<NamedRecord> out;
  const auto add = [&](const Value& v, const auto& self) -> void {
    const std::string where = fn + ": record " + std::to_string(out.size() + 1);
    if (v.kind == Value::Kind::kChar) {
      const std::filesystem::path p(v.text);
      out.push_back({p.stem().string(), read_time_record(p)});
    } else if (v.kind == Value::Kind::kCell) {
      for (const Value& c : v.cells) self(c, self);
    } else if (v.kind == Value::Kind::kStruct && v.numel() != 1) {
      for (size_t e = 0; e < v.numel(); ++e) {
        Value one = Value::structure();
        for (size_t f = 0; f < v.field_names.size(); ++f)
          one.set(v.field_names[f], v.field_values[f + v.field_names.size() * e]);
        self(one, self);
      }
    } else {
      out.push_back({"record_" + std::to_string(out.size() + 1), record_from_value(v, where)});
    }
  };
  for (size_t i = begin; i < end; ++i) add(args[i], add);
  if (out.empty())
    throw InvalidArgument(fn +
                          ": expected one or more records (structs with the fields of "
                          "docs/formats.md, or file names)");
  return out;
}

// Index of the first argument that is an option name (a string among @p names), or args.size().
size_t first_option(const Args& args, size_t from, std::initializer_list<const char*> names) {
  for (size_t i = from; i < args.size(); ++i) {
    if (args[i].kind != Value::Kind::kChar) continue;
    for (const char* n : names)
      if (lower(args[i].text) == n) return i;
  }
  return args.size();
}

void require_args(const std::string& fn, const Args& args, size_t n, const char* usage) {
  if (args.size() < n)
    throw InvalidArgument(fn + ": expected " + std::to_string(n) + " argument(s) or more (" +
                          usage + "), got " + std::to_string(args.size()));
}

std::vector<TimeRecord> plain(const std::vector<NamedRecord>& r) {
  std::vector<TimeRecord> out;
  for (const auto& x : r) out.push_back(x.record);
  return out;
}

// ---------------------------------------------------------------------------------------------
// The functions

// poise_frf(records…, 'transient', P, 'level', L): `poise frf`.
Args frf(const Args& args) {
  const char* fn = "poise_frf";
  const size_t opt = first_option(args, 0, {"transient", "level"});
  const Options o(fn, args, opt, {"transient", "level"});
  FrfOptions fo;
  fo.transient_periods = o.count("transient", 0, 0, 1000000);
  fo.level = o.number("level", fo.level);
  const FrfEstimate est = estimate_frf(plain(collect_records(fn, args, 0, opt)), fo);
  return {frf_to_value(est)};
}

// poise_fit(frf, 'modes', k | 'auto', …): `poise fit --frf`.
Args fit(const Args& args) {
  const char* fn = "poise_fit";
  require_args(fn, args, 1, "frf, 'modes', k");
  const Options o(fn, args, 1,
                  {"modes", "max_modes", "rank", "fmin", "fmax", "inverse_variance", "continuous",
                   "max_iterations", "reweight_passes", "emphasis"});
  FitOptions opt;
  if (o.get("emphasis")) opt.emphasis_exponent = o.number("emphasis", 2.0);
  opt.f_min_hz = o.number("fmin", opt.f_min_hz);
  opt.f_max_hz = o.number("fmax", opt.f_max_hz);
  opt.inverse_variance_weight = o.flag("inverse_variance");
  opt.sampled_zoh = !o.flag("continuous");
  opt.max_iterations = static_cast<int>(o.count("max_iterations", opt.max_iterations, 1, 1000000));
  opt.reweight_passes = static_cast<int>(o.count("reweight_passes", opt.reweight_passes, 0, 1000));
  if (o.get("rank")) opt.rigid_rank = o.count("rank", 0, 0, 1000);
  const Index max_modes = o.count("max_modes", 0, 0, 1000);
  const Value* modes = o.get("modes");
  const bool search = modes && modes->kind == Value::Kind::kChar && modes->text == "auto";
  if (!search) opt.num_modes = o.count("modes", 0, 0, 30);
  const FrfEstimate est = frf_from_value(args[0], std::string(fn) + ": frf");
  std::optional<OrderSearchResult> order;
  if (search || opt.num_modes > 0) {
    // As `poise fit`: the order from the diagram, or the order given with the diagram's start
    // values.
    OrderSearchOptions so;
    so.fit = opt;
    so.max_modes = max_modes;
    if (!search) so.num_modes = opt.num_modes;
    order = select_model_order(est, so);
    opt.num_modes = order->chosen_modes;
  }
  const FitResult res = order                ? order->chosen()
                        : opt.num_modes == 0 ? fit_rigid_compliance(est, opt)
                                             : fit_modal(est, opt);
  const FitReport& r = res.report;
  if (r.status == FitStatus::kFailed) throw ComputationError("fit failed: " + r.message);
  Value model = model_to_value(res.model);
  model.set("sensor_noise_m", from_vector(r.sensor_noise_m));
  Value info = model;
  info.set("modes", modes_to_value(r.modes));
  info.set("rigid_rank", Value::scalar(static_cast<double>(r.rigid_rank)));
  info.set("report", fit_report_to_value(r));
  if (order) info.set("order", order_to_value(*order));
  return {model, info};
}

// poise_design(model, 'fs', fs, 'r', r, 'noise', σ, 'q', q, 'q_s', q_s, 'disturbance', spec):
// `poise design` without --sweep.
Args design(const Args& args) {
  const char* fn = "poise_design";
  require_args(fn, args, 1, "model, 'fs', fs");
  const Options o(fn, args, 1, {"fs", "r", "noise", "q", "q_s", "disturbance"});
  if (!o.get("fs")) throw InvalidArgument(std::string(fn) + ": option 'fs' (Hz) is required");
  const double fs_hz = o.number("fs", 0.0);
  if (!(fs_hz > 0) || !std::isfinite(fs_hz))
    throw InvalidArgument(o.what("fs") + ": expected the sample rate of the observer (Hz) > 0");
  const std::string where = std::string(fn) + ": model";
  const StandardPlant model = model_from_value(args[0], where);
  if (model.system().is_discrete())
    throw InvalidArgument(where + ": expected a continuous model (Ts = 0), as poise_fit returns");
  const double ts = 1.0 / fs_hz;
  std::string spec = "integrator";
  if (const Value* d = o.get("disturbance")) spec = to_string(*d, o.what("disturbance"));
  const DisturbanceModel dm = disturbance_model_from_spec(spec, model.nd());
  ObserverTuning tuning;
  tuning.q = o.number("q", 1.0);
  tuning.q_s = o.number("q_s", 1e-8);
  // σ per sensor: 'auto' (the model's sensor_noise_m; 1 nm without one), one value, or one per
  // sensor (cmd_design.cc, sensor_noise).
  Vector sigma;
  const Value* nv = o.get("noise");
  if (!nv || (nv->kind == Value::Kind::kChar && nv->text == "auto")) {
    sigma = model_sensor_noise(args[0], where);
    if (sigma.size() == 0) sigma = Vector::Constant(model.ny(), 1e-9);
    if (sigma.size() != model.ny())
      throw InvalidArgument(where + ": field 'sensor_noise_m': expected " +
                            std::to_string(model.ny()) + " entries (one per sensor), got " +
                            std::to_string(sigma.size()));
  } else {
    sigma = to_matrix(*nv, o.what("noise")).reshaped();
    if (sigma.size() == 1) sigma = Vector::Constant(model.ny(), sigma(0));
    if (sigma.size() != model.ny())
      throw InvalidArgument(o.what("noise") + ": expected one σ or one per sensor (" +
                            std::to_string(model.ny()) + "), got " + std::to_string(sigma.size()));
    if (!(sigma.array() > 0).all() || !sigma.allFinite())
      throw InvalidArgument(o.what("noise") + ": expected 'auto' or sensor noise σ > 0 (m)");
  }
  // R(r) = r·diag(σ_i²)/σ̄² (docs/method.md §7), r₀ = σ̄²·Ts.
  const Vector var = sigma.cwiseAbs2();
  const double noise_m = std::sqrt(var.mean());
  const Vector shape = var / var.mean();
  if (o.get("r")) {
    tuning.r = o.number("r", 0.0);
    if (!(tuning.r > 0) || !std::isfinite(tuning.r))
      throw InvalidArgument(o.what("r") + ": expected a sensor noise intensity r > 0 (m²·s), got " +
                            format_number(tuning.r, 6));
  } else {
    tuning.r = noise_m * noise_m * ts;
  }
  if ((shape.array() - 1.0).abs().maxCoeff() > 1e-12)
    tuning.R = tuning.r * Matrix(shape.asDiagonal());
  const ObserverDesign d = design_observer(model, dm, tuning, ts);
  if (!d.ok()) throw ObserverDesignError("design: " + d.message);
  Value obs = observer_to_value(d, observer_channels(model));
  obs.set("sensor_noise_m", from_vector(sigma));
  return {obs};
}

// poise_auto(records…, 'out', dir, …): `poise auto`.
Args run_auto_fn(const Args& args) {
  const char* fn = "poise_auto";
  static const std::initializer_list<const char*> known = {
      "out",   "names", "transient", "max_modes", "modes", "rank",
      "noise", "r",     "r_decades", "r_points",  "q",     "q_s"};
  const size_t opt = first_option(args, 0, known);
  const Options o(fn, args, opt, known);
  AutoOptions ao;
  ao.frf.transient_periods = o.count("transient", 1, 0, 1000000);
  ao.order.max_modes = o.count("max_modes", 0, 0, 1000);
  ao.modes = o.auto_or_count("modes", 1, 30);
  ao.rigid_rank = o.auto_or_count("rank", 0, 30);
  if (const Value* n = o.get("noise")) ao.noise_m = to_matrix(*n, o.what("noise")).reshaped();
  if (o.get("r")) ao.r = o.number("r", 0.0);
  ao.r_decades = o.number("r_decades", ao.r_decades);
  ao.r_points_per_decade = o.count("r_points", ao.r_points_per_decade, 1, 20);
  ao.q = o.number("q", ao.q);
  ao.q_s = o.number("q_s", ao.q_s);
  std::vector<NamedRecord> records = collect_records(fn, args, 0, opt);
  if (const Value* n = o.get("names")) {
    const auto names = to_names(*n, o.what("names"));
    if (names.size() != records.size())
      throw InvalidArgument(o.what("names") + ": expected one name per record (" +
                            std::to_string(records.size()) + "), got " +
                            std::to_string(names.size()));
    for (size_t i = 0; i < names.size(); ++i) records[i].name = names[i];
  }
  const AutoResult res = run_auto(records, ao);
  const AutoDocuments doc = auto_documents(res, records);
  if (const Value* out = o.get("out")) write_auto_outputs(to_string(*out, o.what("out")), res, doc);
  Value result = Value::structure();
  result.set("frf", frf_to_value(res.frf));
  const auto fit_value = [](const FitResult& f) {
    Value m = model_to_value(f.model);
    m.set("sensor_noise_m", from_vector(f.report.sensor_noise_m));
    m.set("report", fit_report_to_value(f.report));
    return m;
  };
  result.set("p1", fit_value(res.p1));
  result.set("p2", fit_value(res.p2));
  result.set("order", order_to_value(res.order));
  result.set("observer_p1", observer_to_value(res.observer_p1, observer_channels(res.p1.model)));
  result.set("observer_p2", observer_to_value(res.observer_p2, observer_channels(res.p2.model)));
  result.set("noise_m", from_vector(res.noise_m));
  result.set("T", from_matrix(res.T));
  result.set("warnings", Value::cellstr(res.warnings));
  return {from_json(doc.summary), result};
}

// poise_observer_run(observer, u, y, 'realization', r): ẑ, d̂ and x̂ per sample, stepped by
// ObserverRuntime with u(k−1) and y(k) (u(−1) = 0), as the exported C step function.
Args observer_run(const Args& args) {
  const char* fn = "poise_observer_run";
  require_args(fn, args, 3, "observer, u, y");
  const Options o(fn, args, 3, {"realization"});
  const ObserverDesign d = observer_from_value(args[0], std::string(fn) + ": observer");
  const Matrix u = to_matrix(args[1], std::string(fn) + ": u");
  const Matrix y = to_matrix(args[2], std::string(fn) + ": y");
  require_shape(std::string(fn) + ": u (samples × actuator inputs)", u, -1, d.nu());
  require_shape(std::string(fn) + ": y (samples × sensors, rows as u)", y, u.rows(), d.ny());
  require_finite(std::string(fn) + ": u", u);
  require_finite(std::string(fn) + ": y", y);
  ObserverRealization real = ObserverRealization::kAuto;
  if (const Value* r = o.get("realization")) {
    const std::string s = to_string(*r, o.what("realization"));
    if (s == "modal") {
      real = ObserverRealization::kModal;
    } else if (s == "dense") {
      real = ObserverRealization::kDense;
    } else if (s != "auto") {
      throw InvalidArgument(o.what("realization") + ": expected 'auto', 'modal' or 'dense', got '" +
                            s + "'");
    }
  }
  ObserverRuntime rt(d, real);
  const Index N = u.rows(), nz = d.nz(), nd = d.nd(), n = d.num_states();
  Matrix z_hat(N, nz), d_hat(N, nd), x(N, n);
  Vector u_prev = Vector::Zero(d.nu()), yk(d.ny());
  for (Index k = 0; k < N; ++k) {
    yk = y.row(k).transpose();
    rt.step(u_prev, yk);
    z_hat.row(k) = rt.z_hat().transpose();
    d_hat.row(k) = rt.d_hat().transpose();
    x.row(k) = rt.state().transpose();
    u_prev = u.row(k).transpose();
  }
  return {from_matrix(z_hat), from_matrix(d_hat), from_matrix(x)};
}

// poise_simulate(model, u, 'ts', Ts, 'x0', x0): y of a discrete model, or of the ZOH
// discretization of a continuous one at Ts (poise's c2d and lsim).
Args simulate(const Args& args) {
  const char* fn = "poise_simulate";
  require_args(fn, args, 2, "model, u");
  const Options o(fn, args, 2, {"ts", "x0"});
  const Value& m = args[0];
  const std::string where = std::string(fn) + ": model";
  if (m.kind != Value::Kind::kStruct || m.numel() != 1)
    throw InvalidArgument(where + ": expected a struct with A, B, C, D (and Ts)");
  const auto mat = [&](const char* name) {
    const Value* f = m.field(name);
    if (!f) throw InvalidArgument(where + ": missing field '" + name + "'");
    return to_matrix(*f, where + ": field '" + name + "'");
  };
  const Value* tsv = m.field("Ts");
  const double model_ts = tsv ? to_scalar(*tsv, where + ": field 'Ts'") : 0.0;
  StateSpace sys(mat("A"), mat("B"), mat("C"), mat("D"), model_ts);
  if (!sys.is_discrete()) {
    if (!o.get("ts"))
      throw InvalidArgument(std::string(fn) +
                            ": option 'ts' (s) is required for a continuous model (ZOH)");
    const double ts = o.number("ts", 0.0);
    if (!(ts > 0) || !std::isfinite(ts))
      throw InvalidArgument(o.what("ts") + ": expected a sample time > 0 (s)");
    sys = c2d(sys, ts);
  }
  const Matrix u = to_matrix(args[1], std::string(fn) + ": u");
  require_shape(std::string(fn) + ": u (samples × inputs)", u, -1, sys.num_inputs());
  require_finite(std::string(fn) + ": u", u);
  Vector x0;
  if (const Value* x = o.get("x0")) {
    x0 = to_matrix(*x, o.what("x0")).reshaped();
    if (x0.size() != sys.num_states())
      throw InvalidArgument(o.what("x0") + ": expected " + std::to_string(sys.num_states()) +
                            " entries, got " + std::to_string(x0.size()));
  }
  return {from_matrix(lsim(sys, u, x0))};
}

Args read_record(const Args& args) {
  require_args("poise_read_record", args, 1, "file");
  if (args.size() != 1) throw InvalidArgument("poise_read_record: expected one file name");
  return {record_to_value(read_time_record(to_string(args[0], "poise_read_record: file")))};
}

Args write_record(const Args& args) {
  if (args.size() != 2)
    throw InvalidArgument("poise_write_record: expected a file name and a record struct");
  const std::string path = to_string(args[0], "poise_write_record: file");
  write_time_record(path, record_from_value(args[1], "poise_write_record: record"));
  return {};
}

}  // namespace

CallResult call(const std::string& name, const std::vector<Value>& args, int /*nargout*/) {
  CallResult r;
  try {
    if (name == "frf") {
      r.outputs = frf(args);
    } else if (name == "fit") {
      r.outputs = fit(args);
    } else if (name == "design") {
      r.outputs = design(args);
    } else if (name == "auto") {
      r.outputs = run_auto_fn(args);
    } else if (name == "observer_run") {
      r.outputs = observer_run(args);
    } else if (name == "simulate") {
      r.outputs = simulate(args);
    } else if (name == "read_record") {
      r.outputs = read_record(args);
    } else if (name == "write_record") {
      r.outputs = write_record(args);
    } else {
      r.error_id = "poise:InvalidArgument";
      r.error_message = "poise_gateway: unknown function '" + name + "'";
    }
  } catch (const InvalidArgument& e) {
    r.error_id = "poise:InvalidArgument";
    r.error_message = e.what();
  } catch (const NotStabilizableError& e) {
    r.error_id = "poise:NotStabilizable";
    r.error_message = e.what();
  } catch (const RiccatiError& e) {
    r.error_id = "poise:RiccatiError";
    r.error_message = e.what();
  } catch (const ObserverDesignError& e) {
    r.error_id = "poise:ObserverDesignError";
    r.error_message = e.what();
  } catch (const ComputationError& e) {
    r.error_id = "poise:ComputationError";
    r.error_message = e.what();
  } catch (const std::bad_alloc&) {
    r.error_id = "poise:OutOfMemory";
    r.error_message = "poise: out of memory";
  } catch (const std::exception& e) {
    r.error_id = "poise:Error";
    r.error_message = e.what();
  } catch (...) {
    r.error_id = "poise:Error";
    r.error_message = "poise: unknown error";
  }
  if (!r.error_id.empty()) r.outputs.clear();
  return r;
}

}  // namespace poise::octave
