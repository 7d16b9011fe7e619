// The position-dependent model in JSON and MAT files (see position_model_file.h).
#include "poise/io/position_model_file.h"

#include <cmath>
#include <string>

#include "file_util.h"
#include "json_util.h"
#include "poise/io/atomic_file.h"

namespace poise {
namespace {

using namespace io_detail;

constexpr const char* kFormat = "poise.position_model";
constexpr const char* kParameterOrder = "c_z (modes), D_zu (nu), b_d (modes), D_yd (ny), D_zd";

FitStatus status_of(const fs::path& file, const std::string& w) {
  if (w == "converged") return FitStatus::kConverged;
  if (w == "max_iterations") return FitStatus::kMaxIterations;
  if (w == "ill_conditioned") return FitStatus::kIllConditioned;
  if (w == "failed") return FitStatus::kFailed;
  fail(file,
       "'shared_fit.status': expected converged, max_iterations, ill_conditioned or "
       "failed, got '" +
           w + "'");
}

std::vector<double> vec(const Vector& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}

// A JSON array of numbers as a vector, naming the key.
Vector json_vector(const fs::path& file, const json& a, const std::string& name) {
  if (!a.is_array()) fail(file, "'" + name + "': expected an array of numbers");
  Vector v(static_cast<Index>(a.size()));
  for (size_t i = 0; i < a.size(); ++i) {
    if (!a[i].is_number())
      fail(file, "'" + name + "': entry " + std::to_string(i) + " is not a number");
    v(static_cast<Index>(i)) = a[i].get<double>();
  }
  return v;
}

// A whole number in [lo, hi], naming the key.
Index whole(const fs::path& file, double v, const std::string& name, Index lo, Index hi) {
  if (!std::isfinite(v) || v != std::floor(v) || v < static_cast<double>(lo) ||
      v > static_cast<double>(hi))
    fail(file, "'" + name + "': expected a whole number in " + std::to_string(lo) + " … " +
                   std::to_string(hi) + ", got " + format_number(v));
  return static_cast<Index>(v);
}

PositionModel assemble(const fs::path& file, const PositionModelParts& p) {
  try {
    return PositionModel::from_parts(p);
  } catch (const InvalidArgument& e) {
    fail(file, e.what());
  }
}

}  // namespace

void save_position_model_json(const fs::path& path, const PositionModel& m,
                              const PositionOrder* order) {
  json j;
  j["format"] = kFormat;
  j["version"] = 1;
  j["rigid_rank"] = m.rigid_rank();
  j["freq_hz"] = vec(m.freq_hz());
  j["damping"] = vec(m.damping());
  j["Cy"] = matrix_json(m.Cy());
  j["Bu"] = matrix_json(m.Bu());
  j["Dyu"] = matrix_json(m.Dyu());
  j["positions"] = matrix_json(m.positions());
  j["identified_parameters"] = matrix_json(m.identified_parameters());
  j["parameter_order"] = kParameterOrder;
  j["degree"] = {m.degree_x(), m.degree_y()};
  const auto sc = m.scaling();
  j["scaling"] = {{"cx", sc[0]}, {"sx", sc[1]}, {"cy", sc[2]}, {"sy", sc[3]}};
  j["coefficients"] = matrix_json(m.coefficients());
  if (order) {
    j["order"] = {{"centre", order->centre},
                  {"per_position", order->per_position},
                  {"start_freq_hz", vec(order->freq_hz)},
                  {"centre_decision", order->centre_decision}};
  }
  const FitReport& f = m.shared_fit();
  j["shared_fit"] = {{"status", fit_status_name(f.status)},
                     {"cost", f.cost},
                     {"rigid_rank_decision", f.rigid_rank_decision}};
  if (f.sensor_noise_m.size()) j["shared_fit"]["sensor_noise_m"] = vec(f.sensor_noise_m);
  write_file_atomic(path, j.dump(2) + "\n");
}

void save_position_model_mat(const fs::path& path, const PositionModel& m, MatVersion version) {
  write_file_atomic_with(path, [&](const fs::path& tmp) {
    MatWriter w(tmp, version);
    w.string("format", kFormat);
    w.scalar("version", 1.0);
    w.scalar("rigid_rank", static_cast<double>(m.rigid_rank()));
    w.matrix("freq_hz", m.freq_hz());
    w.matrix("damping", m.damping());
    w.matrix("Cy", m.Cy());
    w.matrix("Bu", m.Bu());
    w.matrix("Dyu", m.Dyu());
    w.matrix("positions", m.positions());
    w.matrix("identified_parameters", m.identified_parameters());
    w.string("parameter_order", kParameterOrder);
    w.matrix("degree", Matrix(Eigen::RowVector2d(static_cast<double>(m.degree_x()),
                                                 static_cast<double>(m.degree_y()))));
    const auto sc = m.scaling();
    w.matrix("scaling", Matrix(Eigen::RowVector4d(sc[0], sc[1], sc[2], sc[3])));
    w.matrix("coefficients", m.coefficients());
    w.string("fit_status", fit_status_name(m.shared_fit().status));
    if (m.shared_fit().sensor_noise_m.size())
      w.matrix("sensor_noise_m", m.shared_fit().sensor_noise_m);
  });
}

void save_position_model(const fs::path& path, const PositionModel& m, const PositionOrder* order) {
  const std::string e = lower_ext(path);
  if (e == ".json") return save_position_model_json(path, m, order);
  if (e == ".mat") return save_position_model_mat(path, m);
  throw InvalidArgument(path.string() + ": unknown position-model format (expected .json or .mat)");
}

PositionModel load_position_model(const fs::path& path) {
  require_readable_file(path);
  const std::string e = lower_ext(path);
  PositionModelParts p;
  if (e == ".json") {
    const json j = parse_json_file(path);
    try {
      if (!j.is_object() || j.value("format", "") != kFormat)
        fail(path, std::string("'format': expected \"") + kFormat +
                       "\" (written by poise fit --records)");
      if (!j.at("rigid_rank").is_number()) fail(path, "'rigid_rank': expected a whole number");
      p.rigid_rank = whole(path, j.at("rigid_rank").get<double>(), "rigid_rank", 0, 6);
      p.freq_hz = json_vector(path, j.at("freq_hz"), "freq_hz");
      p.damping = json_vector(path, j.at("damping"), "damping");
      p.Cy = json_matrix(path, j.at("Cy"), "Cy");
      p.Bu = json_matrix(path, j.at("Bu"), "Bu");
      p.Dyu = json_matrix(path, j.at("Dyu"), "Dyu");
      p.positions = json_matrix(path, j.at("positions"), "positions");
      p.identified_parameters =
          json_matrix(path, j.at("identified_parameters"), "identified_parameters");
      const Vector deg = json_vector(path, j.at("degree"), "degree");
      if (deg.size() != 2) fail(path, "'degree': expected [n_x, n_y]");
      p.degree_x = whole(path, deg(0), "degree", 0, 8);
      p.degree_y = whole(path, deg(1), "degree", 0, 8);
      const json& sc = j.at("scaling");
      if (!sc.is_object()) fail(path, "'scaling': expected {cx, sx, cy, sy}");
      const char* keys[] = {"cx", "sx", "cy", "sy"};
      for (size_t i = 0; i < 4; ++i) {
        if (!sc.at(keys[i]).is_number())
          fail(path, std::string("'scaling.") + keys[i] + "': expected a number");
        p.scaling[i] = sc.at(keys[i]).get<double>();
      }
      p.coefficients = json_matrix(path, j.at("coefficients"), "coefficients");
      if (j.contains("shared_fit")) {
        const json& f = j.at("shared_fit");
        if (!f.is_object()) fail(path, "'shared_fit': expected an object");
        if (f.contains("status"))
          p.shared_fit.status = status_of(path, f.at("status").get<std::string>());
        if (f.contains("cost") && f.at("cost").is_number())
          p.shared_fit.cost = f.at("cost").get<double>();
        p.shared_fit.rigid_rank_decision = f.value("rigid_rank_decision", "");
        if (f.contains("sensor_noise_m"))
          p.shared_fit.sensor_noise_m =
              json_vector(path, f.at("sensor_noise_m"), "shared_fit.sensor_noise_m");
      }
    } catch (const json::exception& ex) {
      fail(path, std::string("malformed position-model file: ") + ex.what());
    }
    // Empty JSON arrays carry no column count.
    if (p.Dyu.size() == 0) p.Dyu = Matrix::Zero(p.Cy.rows(), p.Bu.cols());
  } else if (e == ".mat") {
    MatReader r(path);
    if (VarPtr f = r.get("format", true); to_string_var(path, "format", f.get()) != kFormat)
      fail(path, std::string("variable 'format': expected '") + kFormat + "'");
    p.rigid_rank = whole(path, *r.scalar("rigid_rank", true), "rigid_rank", 0, 6);
    p.freq_hz = r.matrix("freq_hz", true).reshaped();
    p.damping = r.matrix("damping", true).reshaped();
    p.Cy = r.matrix("Cy", true);
    p.Bu = r.matrix("Bu", true);
    p.Dyu = r.matrix("Dyu", true);
    p.positions = r.matrix("positions", true);
    p.identified_parameters = r.matrix("identified_parameters", true);
    const Matrix deg = r.matrix("degree", true);
    if (deg.size() != 2) fail(path, "variable 'degree': expected [n_x, n_y]");
    p.degree_x = whole(path, deg(0), "degree", 0, 8);
    p.degree_y = whole(path, deg(1), "degree", 0, 8);
    const Matrix sc = r.matrix("scaling", true);
    if (sc.size() != 4) fail(path, "variable 'scaling': expected [cx, sx, cy, sy]");
    for (Index i = 0; i < 4; ++i) p.scaling[static_cast<size_t>(i)] = sc(i);
    p.coefficients = r.matrix("coefficients", true);
    if (VarPtr f = r.get("fit_status", false))
      p.shared_fit.status = status_of(path, to_string_var(path, "fit_status", f.get()));
    p.shared_fit.sensor_noise_m = r.matrix("sensor_noise_m", false).reshaped();
  } else {
    throw InvalidArgument(path.string() +
                          ": unknown position-model format (expected .json or .mat)");
  }
  const Vector& s = p.shared_fit.sensor_noise_m;
  for (Index i = 0; i < s.size(); ++i)
    if (!std::isfinite(s(i)) || s(i) <= 0.0)
      fail(path, "sensor_noise_m: entry " + std::to_string(i) + " is not a σ > 0");
  if (s.size() && s.size() != p.Cy.rows())
    fail(path, "sensor_noise_m: expected " + std::to_string(p.Cy.rows()) +
                   " entries (one per sensor row of Cy), got " + std::to_string(s.size()));
  p.shared_fit.rigid_rank = p.rigid_rank;
  return assemble(path, p);
}

}  // namespace poise
