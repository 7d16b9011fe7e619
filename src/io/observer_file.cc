// Observer designs in JSON and MAT files (see poise/io/observer_file.h, docs/formats.md).
#include "poise/io/observer_file.h"

#include <Eigen/Eigenvalues>
#include <cctype>
#include <cmath>
#include <cstdlib>

#include "file_util.h"
#include "json_util.h"
#include "poise/io/export_c.h"

namespace poise {
namespace {

using namespace io_detail;

std::vector<Channel> group(const std::vector<Channel>& all, const std::string& g) {
  std::vector<Channel> out;
  for (const auto& c : all)
    if (c.group == g) out.push_back(c);
  return out;
}

void require_saveable(const ObserverDesign& d, const ObserverChannels& ch) {
  POISE_THROW_UNLESS(d.ok(), "observer: the design failed: " + d.message);
  POISE_THROW_UNLESS(d.ts > 0 && d.M.size() > 0,
                     "observer: only a discrete design (ts > 0) can be saved");
  const auto check = [](const std::vector<Channel>& c, Index n, const char* what) {
    POISE_THROW_UNLESS(c.empty() || static_cast<Index>(c.size()) == n,
                       std::string("observer channels: expected ") + std::to_string(n) + " " +
                           what + " names, got " + std::to_string(c.size()));
  };
  check(ch.u, d.nu(), "u");
  check(ch.y, d.ny(), "y");
  check(ch.z, d.nz(), "z");
  check(ch.d, d.nd(), "d");
}

// The channel list, or generated names when none were given.
std::vector<Channel> or_default(const std::vector<Channel>& c, const char* g, Index n) {
  return c.empty() ? make_channels(g, n, g) : c;
}

struct Parts {
  Matrix Phi, Gamma;
};
Parts parts(const ObserverDesign& d) {
  const Index n = d.num_states();
  const Matrix IMC = Matrix::Identity(n, n) - d.M * d.plant.Cy;
  return {IMC * d.Ad, IMC * d.Bud - d.M * d.plant.Dyu};
}

// The matrices of a design by their file names (JSON keys and MAT variables), the same in both
// formats; `required` ones must be in a MAT-file written elsewhere.
struct Field {
  const char* name;
  Matrix* matrix;
  bool required;
};
std::vector<Field> fields(ObserverDesign& d) {
  AugmentedPlant& a = d.plant;
  return {{"Ad", &d.Ad, true}, {"Bd", &d.Bud, true},  {"M", &d.M, true},     {"L", &d.L, false},
          {"Ac", &a.A, true},  {"Buc", &a.Bu, false}, {"Bwc", &a.Bw, false}, {"Cy", &a.Cy, true},
          {"Cz", &a.Cz, true}, {"Cd", &a.Cd, true},   {"Dyu", &a.Dyu, true}, {"Dzu", &a.Dzu, true}};
}

// Checks the sizes of a loaded design against one another, naming the variable.
void check_loaded(const fs::path& file, const ObserverDesign& d) {
  const Index n = d.plant.A.rows(), nu = d.plant.Bu.cols(), ny = d.plant.Cy.rows();
  const Index nz = d.plant.Cz.rows(), nd = d.plant.Cd.rows();
  const auto shape = [&](const char* name, const Matrix& M, Index r, Index c) {
    if (M.rows() != r || M.cols() != c)
      fail(file, std::string("variable '") + name + "': expected " + shape_string(r, c) + ", got " +
                     shape_string(M.rows(), M.cols()));
  };
  shape("Ac", d.plant.A, n, n);
  shape("Ad", d.Ad, n, n);
  shape("Bd", d.Bud, n, nu);
  shape("M", d.M, n, ny);
  shape("Cy", d.plant.Cy, ny, n);
  shape("Cz", d.plant.Cz, nz, n);
  shape("Cd", d.plant.Cd, nd, n);
  shape("Dyu", d.plant.Dyu, ny, nu);
  shape("Dzu", d.plant.Dzu, nz, nu);
  if (d.L.size()) shape("L", d.L, n, ny);
  if (!(d.ts > 0)) fail(file, "variable 'Ts': expected a sample time > 0 (a discrete observer)");
  if (d.plant.nx + d.plant.na != n)
    fail(file, "variables 'nx', 'na': expected nx + na = " + std::to_string(n));
}

void finish_loaded(const fs::path& file, LoadedObserver& o) {
  ObserverDesign& d = o.design;
  // A model without z (or without d) has 0-row output matrices, which the files hold as empty
  // arrays and read back as 0×0: give them their columns again.
  const Index n = d.plant.A.rows(), nu = d.Bud.cols();
  for (Matrix* m : {&d.plant.Cz, &d.plant.Cd})
    if (m->size() == 0) m->resize(0, n);
  if (d.plant.Dzu.size() == 0 && d.plant.Cz.rows() == 0) d.plant.Dzu.resize(0, nu);
  check_loaded(file, d);
  const auto names = [&](std::vector<Channel>& c, Index n, const char* g) {
    if (c.empty()) c = make_channels(g, n, g);
    if (static_cast<Index>(c.size()) != n)
      fail(file, std::string("the ") + g + " channel names: expected " + std::to_string(n) +
                     ", got " + std::to_string(c.size()));
  };
  names(o.channels.u, d.nu(), "u");
  names(o.channels.y, d.ny(), "y");
  names(o.channels.z, d.nz(), "z");
  names(o.channels.d, d.nd(), "d");
  d.status = ObserverStatus::kSuccess;
  d.message = "loaded from " + file.string();
  d.discrete_poles =
      Eigen::EigenSolver<Matrix>(d.Ad - d.Ad * d.M * d.plant.Cy, false).eigenvalues();
}

}  // namespace

ObserverChannels observer_channels(const StandardPlant& model) {
  const StateSpace& s = model.system();
  return {group(s.inputs(), "u"), group(s.outputs(), "y"), group(s.outputs(), "z"),
          group(s.inputs(), "d")};
}

void save_observer_json(const fs::path& path, const ObserverDesign& d, const ObserverChannels& ch) {
  require_saveable(d, ch);
  const AugmentedPlant& a = d.plant;
  const StateSpace sys = discrete_observer_system(d);
  const Parts p = parts(d);
  json j;
  j["format"] = "poise.observer";
  j["version"] = 1;
  j["kind"] = "discrete_current_estimator";
  j["Ts"] = d.ts;
  j["tuning"] = {{"r", d.tuning.r}, {"q", d.tuning.q}, {"q_s", d.tuning.q_s}};
  if (d.tuning.R.size()) j["tuning"]["R"] = matrix_json(d.tuning.R);
  j["disturbance_model"] = {{"kind", d.disturbance.kind},
                            {"Aa", matrix_json(d.disturbance.Aa)},
                            {"Ba", matrix_json(d.disturbance.Ba)},
                            {"Ca", matrix_json(d.disturbance.Ca)},
                            {"Da", matrix_json(d.disturbance.Da)}};
  j["channels"] = {{"u", channels_json(or_default(ch.u, "u", d.nu()))},
                   {"y", channels_json(or_default(ch.y, "y", d.ny()))},
                   {"z", channels_json(or_default(ch.z, "z", d.nz()))},
                   {"d", channels_json(or_default(ch.d, "d", d.nd()))}};
  j["nx"] = a.nx;
  j["na"] = a.na;
  j["estimator"] = {{"A", matrix_json(sys.A())},
                    {"B", matrix_json(sys.B())},
                    {"C", matrix_json(sys.C())},
                    {"D", matrix_json(sys.D())}};
  j["Phi"] = matrix_json(p.Phi);
  j["Gamma"] = matrix_json(p.Gamma);
  ObserverDesign copy = d;
  for (const Field& f : fields(copy)) j[f.name] = matrix_json(*f.matrix);
  json poles = json::array();
  for (Index i = 0; i < d.discrete_poles.size(); ++i)
    poles.push_back({d.discrete_poles(i).real(), d.discrete_poles(i).imag()});
  j["discrete_poles"] = poles;
  write_file_atomic(path, j.dump(1) + "\n");
}

void save_observer_mat(const fs::path& path, const ObserverDesign& d, const ObserverChannels& ch,
                       MatVersion version) {
  require_saveable(d, ch);
  const AugmentedPlant& a = d.plant;
  const StateSpace sys = discrete_observer_system(d);
  const Parts p = parts(d);
  std::vector<std::string> in, in_g, out, out_g;
  for (const auto& c : or_default(ch.u, "u", d.nu())) in.push_back(c.name), in_g.push_back("u");
  for (const auto& c : or_default(ch.y, "y", d.ny())) in.push_back(c.name), in_g.push_back("y");
  for (const auto& c : or_default(ch.z, "z", d.nz()))
    out.push_back(c.name + "_hat"), out_g.push_back("z_hat");
  for (const auto& c : or_default(ch.d, "d", d.nd()))
    out.push_back(c.name + "_hat"), out_g.push_back("d_hat");
  write_file_atomic_with(path, [&](const fs::path& tmp) {
    MatWriter w(tmp, version);
    w.matrix("A", sys.A());
    w.matrix("B", sys.B());
    w.matrix("C", sys.C());
    w.matrix("D", sys.D());
    w.scalar("Ts", d.ts);
    w.names("input_names", in);
    w.names("input_groups", in_g);
    w.names("output_names", out);
    w.names("output_groups", out_g);
    w.matrix("Phi", p.Phi);
    w.matrix("Gamma", p.Gamma);
    ObserverDesign copy = d;
    for (const Field& f : fields(copy)) w.matrix(f.name, *f.matrix);
    w.scalar("nx", static_cast<double>(a.nx));
    w.scalar("na", static_cast<double>(a.na));
    w.scalar("r", d.tuning.r);
    w.scalar("q", d.tuning.q);
    w.scalar("q_s", d.tuning.q_s);
    w.string("disturbance_model", d.disturbance.kind);
  });
}

void save_observer(const fs::path& path, const ObserverDesign& d, const ObserverChannels& ch) {
  const std::string e = lower_ext(path);
  if (e == ".json") return save_observer_json(path, d, ch);
  if (e == ".mat") return save_observer_mat(path, d, ch);
  if (e == ".h") {
    require_saveable(d, ch);
    std::string stem = path.stem().string();
    for (char& c : stem)
      if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
    if (stem.empty() || std::isdigit(static_cast<unsigned char>(stem[0]))) stem = "poise_" + stem;
    return write_observer_c_header(d, path, stem);
  }
  throw InvalidArgument(path.string() + ": unknown observer format (expected .json, .mat or .h)");
}

LoadedObserver load_observer(const fs::path& path) {
  require_readable_file(path);
  LoadedObserver o;
  ObserverDesign& d = o.design;
  AugmentedPlant& a = d.plant;
  const std::string e = lower_ext(path);
  if (e == ".json") {
    const json j = parse_json_file(path);
    try {
      if (j.value("format", "") != "poise.observer")
        fail(path, "'format': expected \"poise.observer\" (written by poise design)");
      d.ts = j.at("Ts").get<double>();
      for (const Field& f : fields(d))
        if (f.required || j.contains(f.name)) *f.matrix = json_matrix(path, j.at(f.name), f.name);
      a.nx = j.at("nx").get<Index>();
      a.na = j.at("na").get<Index>();
      const json& t = j.at("tuning");
      d.tuning.r = t.at("r").get<double>();
      d.tuning.q = t.value("q", 1.0);
      d.tuning.q_s = t.value("q_s", 0.0);
      if (t.contains("R")) d.tuning.R = json_matrix(path, t.at("R"), "tuning.R");
      const json& dm = j.at("disturbance_model");
      d.disturbance.kind = dm.value("kind", "custom");
      d.disturbance.Aa = json_matrix(path, dm.at("Aa"), "disturbance_model.Aa");
      d.disturbance.Ba = json_matrix(path, dm.at("Ba"), "disturbance_model.Ba");
      d.disturbance.Ca = json_matrix(path, dm.at("Ca"), "disturbance_model.Ca");
      d.disturbance.Da = json_matrix(path, dm.at("Da"), "disturbance_model.Da");
      const json& ch = j.at("channels");
      o.channels = {json_channels(path, ch.at("u"), "channels.u"),
                    json_channels(path, ch.at("y"), "channels.y"),
                    json_channels(path, ch.at("z"), "channels.z"),
                    json_channels(path, ch.at("d"), "channels.d")};
    } catch (const json::exception& ex) {
      fail(path, std::string("malformed observer file: ") + ex.what());
    }
    // Empty JSON arrays carry no column count: give the empty blocks their shapes.
    const Index n = a.A.rows();
    if (a.Bu.size() == 0) a.Bu = Matrix::Zero(n, d.Bud.cols());
    if (a.Dyu.size() == 0) a.Dyu = Matrix::Zero(a.Cy.rows(), a.Bu.cols());
    if (a.Dzu.size() == 0) a.Dzu = Matrix::Zero(a.Cz.rows(), a.Bu.cols());
    if (a.Cd.size() == 0) a.Cd.resize(0, n);
  } else if (e == ".mat") {
    MatReader r(path);
    d.ts = *r.scalar("Ts", true);
    for (const Field& f : fields(d)) *f.matrix = r.matrix(f.name, f.required);
    a.nx = static_cast<Index>(*r.scalar("nx", true));
    a.na = static_cast<Index>(*r.scalar("na", true));
    d.tuning.r = r.scalar("r", false).value_or(0.0);
    d.tuning.q = r.scalar("q", false).value_or(0.0);
    d.tuning.q_s = r.scalar("q_s", false).value_or(0.0);
    if (VarPtr v = r.get("disturbance_model", false))
      d.disturbance.kind = to_string_var(path, "disturbance_model", v.get());
    if (a.Bu.size() == 0) a.Bu = Matrix::Zero(a.A.rows(), d.Bud.cols());
    const auto in = r.names("input_names"), in_g = r.names("input_groups");
    const auto out = r.names("output_names"), out_g = r.names("output_groups");
    if (in.size() == in_g.size())
      for (size_t i = 0; i < in.size(); ++i)
        (in_g[i] == "u" ? o.channels.u : o.channels.y).push_back({in[i], in_g[i]});
    const auto strip = [](std::string s) {
      return s.size() > 4 && s.ends_with("_hat") ? s.substr(0, s.size() - 4) : s;
    };
    if (out.size() == out_g.size())
      for (size_t i = 0; i < out.size(); ++i) {
        if (out_g[i] == "z_hat")
          o.channels.z.push_back({strip(out[i]), "z"});
        else
          o.channels.d.push_back({strip(out[i]), "d"});
      }
  } else {
    throw InvalidArgument(path.string() + ": unknown observer format (expected .json or .mat)");
  }
  finish_loaded(path, o);
  return o;
}

}  // namespace poise

namespace poise {

DisturbanceModel disturbance_model_from_spec(const std::string& spec, Index nd) {
  const auto bad = [&](const std::string& why) -> DisturbanceModel {
    throw InvalidArgument("disturbance model '" + spec + "': " + why +
                          " (expected integrator, double-integrator, resonator:F[:ZETA] or "
                          "low-pass:F, F in Hz)");
  };
  std::vector<std::string> parts;
  size_t start = 0;
  for (;;) {
    const size_t colon = spec.find(':', start);
    parts.push_back(spec.substr(start, colon - start));
    if (colon == std::string::npos) break;
    start = colon + 1;
  }
  const auto number = [&](size_t i) {
    char* end = nullptr;
    const double v = std::strtod(parts[i].c_str(), &end);
    if (parts[i].empty() || *end != '\0' || !std::isfinite(v) || v <= 0)
      bad("'" + parts[i] + "' is not a positive number");
    return v;
  };
  const std::string& kind = parts[0];
  if (kind == "integrator" && parts.size() == 1) return DisturbanceModel::integrator(nd);
  if (kind == "double-integrator" && parts.size() == 1)
    return DisturbanceModel::double_integrator(nd);
  if (kind == "resonator" && (parts.size() == 2 || parts.size() == 3))
    return DisturbanceModel::resonator(nd, number(1), parts.size() == 3 ? number(2) : 0.01);
  if (kind == "low-pass" && parts.size() == 2) return DisturbanceModel::low_pass(nd, number(1));
  return bad("unknown kind or wrong number of parameters");
}

}  // namespace poise
