// Observer designs in JSON and MAT files (see poise/io/observer_file.h, docs/formats.md).
#include "poise/io/observer_file.h"

#include <Eigen/Eigenvalues>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <functional>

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

// The parts a fixed and a scheduled observer file share: the tuning, the disturbance model and
// the channel names (JSON).
void write_tuning_json(json& j, const ObserverDesign& d, const ObserverChannels& ch) {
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
}

// The parts a fixed and a scheduled observer file share: the tuning, the disturbance model and
// the channel names (JSON).
void read_tuning_json(const fs::path& path, const json& j, ObserverTuning& tuning,
                      DisturbanceModel& disturbance, ObserverChannels& channels) {
  const json& t = j.at("tuning");
  tuning.r = t.at("r").get<double>();
  tuning.q = t.value("q", 1.0);
  tuning.q_s = t.value("q_s", 0.0);
  if (t.contains("R")) tuning.R = json_matrix(path, t.at("R"), "tuning.R");
  const json& dm = j.at("disturbance_model");
  disturbance.kind = dm.value("kind", "custom");
  disturbance.Aa = json_matrix(path, dm.at("Aa"), "disturbance_model.Aa");
  disturbance.Ba = json_matrix(path, dm.at("Ba"), "disturbance_model.Ba");
  disturbance.Ca = json_matrix(path, dm.at("Ca"), "disturbance_model.Ca");
  disturbance.Da = json_matrix(path, dm.at("Da"), "disturbance_model.Da");
  const json& ch = j.at("channels");
  channels = {
      json_channels(path, ch.at("u"), "channels.u"), json_channels(path, ch.at("y"), "channels.y"),
      json_channels(path, ch.at("z"), "channels.z"), json_channels(path, ch.at("d"), "channels.d")};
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
  write_tuning_json(j, d, ch);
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
      read_tuning_json(path, j, d.tuning, d.disturbance, o.channels);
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

// ---------------------------------------------------------------------------------------------
// The position-scheduled observer

namespace {

constexpr const char* kScheduledFormat = "poise.scheduled_observer";
constexpr const char* kHandover =
    "nearest design: the design at the grid point nearest to the position (x, y) of the POI and "
    "the hood runs; when the position has moved more than half a spacing along an axis from the "
    "design in use, the estimate x(k-1) is handed unchanged to the nearest design (the shared "
    "coordinates) and that one runs on; outside the grid, the nearest edge point";
constexpr const char* kCoordinates =
    "shared by every design: a (position, velocity) pair per mode of the position model, rigid "
    "first, then the disturbance model's states";

// The design's parts a scheduled file stores (the required ones of an observer file).
std::vector<Field> stored_fields(ObserverDesign& d) {
  std::vector<Field> out;
  for (const Field& f : fields(d))
    if (f.required) out.push_back(f);
  return out;
}

double grid_spacing(const Vector& g) {
  return g.size() > 1 ? (g(g.size() - 1) - g(0)) / static_cast<double>(g.size() - 1) : 0.0;
}

void require_saveable_schedule(const ScheduledObserverDesign& s, const ObserverChannels& ch) {
  POISE_THROW_UNLESS(s.nx() >= 1 && s.ny_grid() >= 1 &&
                         static_cast<Index>(s.designs.size()) == s.nx() * s.ny_grid(),
                     "scheduled observer: expected one design per grid point");
  const ObserverDesign& d0 = s.designs.front();
  for (size_t i = 0; i < s.designs.size(); ++i) {
    const ObserverDesign& d = s.designs[i];
    require_saveable(d, ch);
    POISE_THROW_UNLESS(d.num_states() == d0.num_states() && d.nu() == d0.nu() &&
                           d.ny() == d0.ny() && d.nz() == d0.nz() && d.nd() == d0.nd() &&
                           d.ts == d0.ts,
                       "scheduled observer: design " + std::to_string(i) +
                           " differs in its sizes or Ts from the first");
  }
}

// Checks a grid axis read from a file: finite, strictly increasing, evenly spaced.
void check_grid(const fs::path& file, const Vector& g, const std::string& name) {
  if (g.size() < 1) fail(file, "'" + name + "': expected at least one grid point");
  if (!g.allFinite()) fail(file, "'" + name + "': expected finite positions (m)");
  const double h = grid_spacing(g);
  if (g.size() > 1 && !(h > 0.0)) fail(file, "'" + name + "': expected increasing positions");
  for (Index i = 1; i < g.size(); ++i)
    if (std::abs(g(i) - g(i - 1) - h) > 1e-9 * std::max(1.0, std::abs(h)) + 1e-12)
      fail(file,
           "'" + name + "': expected evenly spaced positions (point " + std::to_string(i) + ")");
}

// Gives every design the shared settings of the file, checks it and its sizes against the
// first one.
void finish_schedule(const fs::path& file, LoadedScheduledObserver& o,
                     const ObserverDesign& shared) {
  std::vector<ObserverDesign>& ds = o.design.designs;
  for (size_t i = 0; i < ds.size(); ++i) {
    ObserverDesign& d = ds[i];
    d.ts = shared.ts;
    d.tuning = shared.tuning;
    d.disturbance = shared.disturbance;
    d.plant.nx = shared.plant.nx;
    d.plant.na = shared.plant.na;
    if (d.plant.Bu.size() == 0) d.plant.Bu = Matrix::Zero(d.plant.A.rows(), d.Bud.cols());
    LoadedObserver one{std::move(d), o.channels};
    try {
      finish_loaded(file, one);
    } catch (const InvalidArgument& e) {
      throw InvalidArgument(std::string(e.what()) + " (design " + std::to_string(i) + ")");
    }
    d = std::move(one.design);
    if (i == 0) {
      o.channels = one.channels;
    } else {
      const ObserverDesign& d0 = ds.front();
      if (d.num_states() != d0.num_states() || d.nu() != d0.nu() || d.ny() != d0.ny() ||
          d.nz() != d0.nz() || d.nd() != d0.nd())
        fail(file, "design " + std::to_string(i) + ": expected the sizes of design 0");
    }
  }
}

// One part of every design from a 3-D MAT array (rows × columns × designs).
void read_stack(MatReader& r, const char* name, std::vector<ObserverDesign>& ds,
                const std::function<Matrix&(ObserverDesign&)>& part) {
  const fs::path& file = r.path();
  VarPtr v = r.get(name, true);
  const Index G = static_cast<Index>(ds.size());
  const Index k3 = v->rank >= 3 ? static_cast<Index>(v->dims[2]) : 1;
  if (v->class_type != MAT_C_DOUBLE || v->data_type != MAT_T_DOUBLE || v->isComplex ||
      v->rank < 2 || v->rank > 3 || k3 != G)
    fail(file, std::string("variable '") + name + "': expected a real double array of " +
                   std::to_string(G) + " matrices (rows × columns × designs)");
  const Index rows = static_cast<Index>(v->dims[0]), cols = static_cast<Index>(v->dims[1]);
  const double* data = static_cast<const double*>(v->data);
  if (!data && rows * cols * G > 0) fail(file, std::string("variable '") + name + "': no data");
  for (Index g = 0; g < G; ++g) {
    Matrix& m = part(ds[static_cast<size_t>(g)]);
    m.resize(rows, cols);
    for (Index j = 0; j < cols; ++j)
      for (Index i = 0; i < rows; ++i) {
        const double x = data[static_cast<size_t>(i + rows * j + rows * cols * g)];
        if (!std::isfinite(x))
          fail(file, std::string("variable '") + name + "': design " + std::to_string(g) +
                         " has an entry that is not finite");
        m(i, j) = x;
      }
  }
}

}  // namespace

void save_scheduled_observer_json(const fs::path& path, const ScheduledObserverDesign& s,
                                  const ObserverChannels& ch) {
  require_saveable_schedule(s, ch);
  const ObserverDesign& d = s.designs.front();
  json j;
  j["format"] = kScheduledFormat;
  j["version"] = 1;
  j["kind"] = "position_scheduled_current_estimator";
  j["Ts"] = d.ts;
  write_tuning_json(j, d, ch);
  j["nx"] = d.plant.nx;
  j["na"] = d.plant.na;
  const double hx = grid_spacing(s.grid_x), hy = grid_spacing(s.grid_y);
  j["grid"] = {{"x_m", to_json(s.grid_x)},
               {"y_m", to_json(s.grid_y)},
               {"spacing_m", json::array({hx, hy})},
               {"designs", s.designs.size()},
               {"order", "x fastest: design i + nx*j sits at (x_m[i], y_m[j])"}};
  j["coordinates"] = kCoordinates;
  j["handover"] = {{"rule", kHandover}, {"tolerance_m", json::array({0.5 * hx, 0.5 * hy})}};
  json parts = json::object();
  for (const ObserverDesign& di : s.designs) {
    ObserverDesign copy = di;
    for (const Field& f : stored_fields(copy)) parts[f.name].push_back(matrix_json(*f.matrix));
  }
  j["designs"] = parts;
  write_file_atomic(path, j.dump() + "\n");
}

void save_scheduled_observer_mat(const fs::path& path, const ScheduledObserverDesign& s,
                                 const ObserverChannels& ch, MatVersion version) {
  require_saveable_schedule(s, ch);
  const ObserverDesign& d = s.designs.front();
  std::vector<std::string> in, in_g, out, out_g;
  for (const auto& c : or_default(ch.u, "u", d.nu())) in.push_back(c.name), in_g.push_back("u");
  for (const auto& c : or_default(ch.y, "y", d.ny())) in.push_back(c.name), in_g.push_back("y");
  for (const auto& c : or_default(ch.z, "z", d.nz()))
    out.push_back(c.name + "_hat"), out_g.push_back("z_hat");
  for (const auto& c : or_default(ch.d, "d", d.nd()))
    out.push_back(c.name + "_hat"), out_g.push_back("d_hat");
  write_file_atomic_with(path, [&](const fs::path& tmp) {
    MatWriter w(tmp, version);
    w.string("format", kScheduledFormat);
    w.scalar("Ts", d.ts);
    w.matrix("grid_x", s.grid_x);
    w.matrix("grid_y", s.grid_y);
    w.matrix("spacing_m",
             Matrix(Eigen::RowVector2d(grid_spacing(s.grid_x), grid_spacing(s.grid_y))));
    w.string("handover", kHandover);
    w.string("coordinates", kCoordinates);
    w.names("input_names", in);
    w.names("input_groups", in_g);
    w.names("output_names", out);
    w.names("output_groups", out_g);
    w.scalar("nx", static_cast<double>(d.plant.nx));
    w.scalar("na", static_cast<double>(d.plant.na));
    w.scalar("r", d.tuning.r);
    w.scalar("q", d.tuning.q);
    w.scalar("q_s", d.tuning.q_s);
    w.string("disturbance_model", d.disturbance.kind);
    if (d.tuning.R.size()) w.matrix("R", d.tuning.R);
    w.matrix("disturbance_Aa", d.disturbance.Aa);
    w.matrix("disturbance_Ba", d.disturbance.Ba);
    w.matrix("disturbance_Ca", d.disturbance.Ca);
    w.matrix("disturbance_Da", d.disturbance.Da);
    ObserverDesign first = d;
    const std::vector<Field> names = stored_fields(first);
    for (size_t f = 0; f < names.size(); ++f) {
      const Index rows = names[f].matrix->rows(), cols = names[f].matrix->cols();
      std::vector<double> data;
      data.reserve(static_cast<size_t>(rows * cols) * s.designs.size());
      for (const ObserverDesign& di : s.designs) {
        ObserverDesign copy = di;
        const Matrix& m = *stored_fields(copy)[f].matrix;
        data.insert(data.end(), m.data(), m.data() + m.size());  // column-major, as MATLAB
      }
      w.array3(names[f].name, std::move(data), static_cast<size_t>(rows), static_cast<size_t>(cols),
               s.designs.size());
    }
  });
}

void save_scheduled_observer(const fs::path& path, const ScheduledObserverDesign& s,
                             const ObserverChannels& ch) {
  const std::string e = lower_ext(path);
  if (e == ".json") return save_scheduled_observer_json(path, s, ch);
  if (e == ".mat") return save_scheduled_observer_mat(path, s, ch);
  if (e == ".h") {
    require_saveable_schedule(s, ch);
    std::string stem = path.stem().string();
    for (char& c : stem)
      if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
    if (stem.empty() || std::isdigit(static_cast<unsigned char>(stem[0]))) stem = "poise_" + stem;
    return write_scheduled_observer_c_header(s, path, stem);
  }
  throw InvalidArgument(path.string() +
                        ": unknown scheduled-observer format (expected .json, .mat or .h)");
}

LoadedScheduledObserver load_scheduled_observer(const fs::path& path) {
  require_readable_file(path);
  LoadedScheduledObserver o;
  ObserverDesign shared;
  std::vector<ObserverDesign>& ds = o.design.designs;
  const std::string e = lower_ext(path);
  const auto size_designs = [&](double count) {
    const Index want = o.design.nx() * o.design.ny_grid();
    if (want > 100000) fail(path, "the grid has more than 100000 points");
    if (count != static_cast<double>(want))
      fail(path, "expected " + std::to_string(want) + " designs (one per grid point)");
    ds.resize(static_cast<size_t>(want));
  };
  if (e == ".json") {
    const json j = parse_json_file(path);
    try {
      if (!j.is_object() || j.value("format", "") != kScheduledFormat)
        fail(path, std::string("'format': expected \"") + kScheduledFormat +
                       "\" (written by poise design --position-model)");
      shared.ts = j.at("Ts").get<double>();
      shared.plant.nx = j.at("nx").get<Index>();
      shared.plant.na = j.at("na").get<Index>();
      read_tuning_json(path, j, shared.tuning, shared.disturbance, o.channels);
      const json& g = j.at("grid");
      const auto axis = [&](const char* key) {
        const Matrix m = json_matrix(path, json::array({g.at(key)}), std::string("grid.") + key);
        return Vector(m.row(0).transpose());
      };
      o.design.grid_x = axis("x_m");
      o.design.grid_y = axis("y_m");
      check_grid(path, o.design.grid_x, "grid.x_m");
      check_grid(path, o.design.grid_y, "grid.y_m");
      const json& parts = j.at("designs");
      if (!parts.is_object()) fail(path, "'designs': expected an object of arrays");
      ObserverDesign probe;
      const std::vector<Field> names = stored_fields(probe);
      const json& first = parts.at(names.front().name);
      if (!first.is_array())
        fail(path, std::string("'designs.") + names.front().name + "': expected an array");
      size_designs(static_cast<double>(first.size()));
      for (size_t f = 0; f < names.size(); ++f) {
        const json& a = parts.at(names[f].name);
        const std::string key = std::string("designs.") + names[f].name;
        if (!a.is_array() || a.size() != ds.size())
          fail(path, "'" + key + "': expected " + std::to_string(ds.size()) + " matrices");
        for (size_t i = 0; i < ds.size(); ++i)
          *stored_fields(ds[i])[f].matrix =
              json_matrix(path, a[i], key + "[" + std::to_string(i) + "]");
      }
    } catch (const json::exception& ex) {
      fail(path, std::string("malformed scheduled-observer file: ") + ex.what());
    }
    for (ObserverDesign& d : ds) {
      const Index n = d.plant.A.rows();
      if (d.plant.Dyu.size() == 0) d.plant.Dyu = Matrix::Zero(d.plant.Cy.rows(), d.Bud.cols());
      if (d.plant.Dzu.size() == 0) d.plant.Dzu = Matrix::Zero(d.plant.Cz.rows(), d.Bud.cols());
      if (d.plant.Cd.size() == 0) d.plant.Cd.resize(0, n);
    }
  } else if (e == ".mat") {
    MatReader r(path);
    if (VarPtr f = r.get("format", true);
        to_string_var(path, "format", f.get()) != kScheduledFormat)
      fail(path, std::string("variable 'format': expected '") + kScheduledFormat + "'");
    shared.ts = *r.scalar("Ts", true);
    const double nx = *r.scalar("nx", true), na = *r.scalar("na", true);
    if (!(nx >= 0 && nx <= 100000 && na >= 0 && na <= 100000 && nx == std::floor(nx) &&
          na == std::floor(na)))
      fail(path, "variables 'nx', 'na': expected whole numbers of states");
    shared.plant.nx = static_cast<Index>(nx);
    shared.plant.na = static_cast<Index>(na);
    shared.tuning.r = r.scalar("r", false).value_or(0.0);
    shared.tuning.q = r.scalar("q", false).value_or(0.0);
    shared.tuning.q_s = r.scalar("q_s", false).value_or(0.0);
    if (VarPtr v = r.get("disturbance_model", false))
      shared.disturbance.kind = to_string_var(path, "disturbance_model", v.get());
    shared.tuning.R = r.matrix("R", false);
    shared.disturbance.Aa = r.matrix("disturbance_Aa", true);
    shared.disturbance.Ba = r.matrix("disturbance_Ba", true);
    shared.disturbance.Ca = r.matrix("disturbance_Ca", true);
    shared.disturbance.Da = r.matrix("disturbance_Da", true);
    o.design.grid_x = r.matrix("grid_x", true).reshaped();
    o.design.grid_y = r.matrix("grid_y", true).reshaped();
    check_grid(path, o.design.grid_x, "grid_x");
    check_grid(path, o.design.grid_y, "grid_y");
    size_designs(static_cast<double>(o.design.nx() * o.design.ny_grid()));
    ObserverDesign probe;
    const std::vector<Field> names = stored_fields(probe);
    for (size_t f = 0; f < names.size(); ++f)
      read_stack(r, names[f].name, ds,
                 [f](ObserverDesign& d) -> Matrix& { return *stored_fields(d)[f].matrix; });
    const auto in = r.names("input_names"), in_g = r.names("input_groups");
    const auto out = r.names("output_names"), out_g = r.names("output_groups");
    if (in.size() == in_g.size())
      for (size_t i = 0; i < in.size(); ++i)
        (in_g[i] == "u" ? o.channels.u : o.channels.y).push_back({in[i], in_g[i]});
    const auto strip = [](std::string s) {
      return s.size() > 4 && s.ends_with("_hat") ? s.substr(0, s.size() - 4) : s;
    };
    if (out.size() == out_g.size())
      for (size_t i = 0; i < out.size(); ++i)
        (out_g[i] == "z_hat" ? o.channels.z : o.channels.d)
            .push_back({strip(out[i]), out_g[i] == "z_hat" ? "z" : "d"});
  } else {
    throw InvalidArgument(path.string() +
                          ": unknown scheduled-observer format (expected .json or .mat)");
  }
  finish_schedule(path, o, shared);
  return o;
}

bool is_scheduled_observer_file(const fs::path& path) {
  try {
    require_readable_file(path);
    const std::string e = lower_ext(path);
    if (e == ".json") {
      const json j = parse_json_file(path);
      return j.is_object() && j.value("format", "") == kScheduledFormat;
    }
    if (e == ".mat") {
      MatReader r(path);
      return r.get("grid_x", false) != nullptr;
    }
  } catch (const std::exception&) {
  }
  return false;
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
