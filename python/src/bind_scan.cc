// Python bindings of the moving POI (docs/method.md §9): the scan path, the position-dependent
// model, the scheduled observer and poise scan's chain with its summary.
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "bindings.h"
#include "poise/core/error.h"
#include "poise/ident/position_model.h"
#include "poise/io/config.h"
#include "poise/io/report.h"
#include "poise/io/scan_output.h"
#include "poise/observer/scheduled.h"
#include "poise/pipeline/scan.h"
#include "poise/stage/scan.h"

namespace poise::python {

void bind_scan(py::module_& m) {
  py::class_<ScanSpec>(m, "ScanSpec", "The meander of a moving POI (TOML [scan]).")
      .def(py::init([](double x_min, double x_max, double y_min, double y_max, Index lines,
                       double speed) {
             ScanSpec s;
             s.x_min_m = x_min;
             s.x_max_m = x_max;
             s.y_min_m = y_min;
             s.y_max_m = y_max;
             s.lines = lines;
             s.speed_m_s = speed;
             return s;
           }),
           py::kw_only(), py::arg("x_min_m") = -0.15, py::arg("x_max_m") = 0.15,
           py::arg("y_min_m") = -0.15, py::arg("y_max_m") = 0.15, py::arg("lines") = 7,
           py::arg("speed_m_s") = 0.25)
      .def_readwrite("x_min_m", &ScanSpec::x_min_m)
      .def_readwrite("x_max_m", &ScanSpec::x_max_m)
      .def_readwrite("y_min_m", &ScanSpec::y_min_m)
      .def_readwrite("y_max_m", &ScanSpec::y_max_m)
      .def_readwrite("lines", &ScanSpec::lines)
      .def_readwrite("speed_m_s", &ScanSpec::speed_m_s);
  py::class_<ScanPath>(m, "ScanPath",
                       "Scan lines along x at constant speed, half-circle turnarounds.")
      .def(py::init<const ScanSpec&>(), py::arg("spec") = ScanSpec{})
      .def_property_readonly("duration_s", &ScanPath::duration_s)
      .def_property_readonly("line_spacing_m", &ScanPath::line_spacing_m)
      .def(
          "position",
          [](const ScanPath& p, double t) {
            const PlatePoint q = p.position(t);
            return std::make_tuple(q.x_m, q.y_m);
          },
          py::arg("t"), "ρ(t) as (x, y) in m.")
      .def("sample", &ScanPath::sample, py::arg("fs_hz"), "ρ(k/fs), N×2.")
      .def("extent", &ScanPath::extent, "(x_min, x_max, y_min, y_max) with the turnarounds.");

  py::class_<PositionModel>(
      m, "PositionModel",
      "A modal model with shared poles whose d- and z-entries are interpolated over the position.")
      .def_property_readonly("rigid_rank", &PositionModel::rigid_rank)
      .def_property_readonly("num_flexible", &PositionModel::num_flexible)
      .def_property_readonly("freq_hz", &PositionModel::freq_hz)
      .def_property_readonly("damping", &PositionModel::damping)
      .def_property_readonly("positions", &PositionModel::positions)
      .def_property_readonly("identified_parameters", &PositionModel::identified_parameters)
      .def_property_readonly(
          "degree",
          [](const PositionModel& p) { return std::make_tuple(p.degree_x(), p.degree_y()); })
      .def("parameters_at", &PositionModel::parameters_at, py::arg("x_m"), py::arg("y_m"),
           "[c_z (modes); D_zu (nu); b_d (modes); D_yd (ny); D_zd] at (x, y).")
      .def(
          "plant_at",
          [](const PositionModel& p, double x, double y) {
            return plant_as_dict(p.plant_at(x, y));
          },
          py::arg("x_m"), py::arg("y_m"),
          "The continuous standard plant at (x, y) (a dictionary as Stage.standard_plant), in "
          "coordinates shared by every position.");
  m.def(
      "fit_position_model",
      [](const std::vector<std::tuple<double, double, FrfEstimate>>& frfs, Index num_modes,
         std::optional<Index> rigid_rank, double f_min_hz, double f_max_hz, Index degree_x,
         Index degree_y) {
        std::vector<PositionFrf> in;
        for (const auto& [x, y, f] : frfs) in.push_back({x, y, f});
        PositionFitOptions o;
        o.fit.num_modes = num_modes;
        o.fit.rigid_rank = rigid_rank;
        o.fit.f_min_hz = f_min_hz;
        o.fit.f_max_hz = f_max_hz;
        o.degree_x = degree_x;
        o.degree_y = degree_y;
        py::gil_scoped_release release;
        return fit_position_model(in, o);
      },
      py::arg("frfs"), py::kw_only(), py::arg("num_modes"), py::arg("rigid_rank") = py::none(),
      py::arg("f_min_hz") = 0.0, py::arg("f_max_hz") = 0.0, py::arg("degree_x") = -1,
      py::arg("degree_y") = -1,
      "One modal fit over FRFs measured at several positions [(x, y, FrfEstimate)], shared poles, "
      "the position-wise entries interpolated (docs/method.md §9).");
  m.def(
      "position_model_error",
      [](const PositionModel& model, double x, double y, const FrfEstimate& f, double lo,
         double hi) {
        return position_model_error(model, PositionFrf{x, y, f}, lo, hi);
      },
      py::arg("model"), py::arg("x_m"), py::arg("y_m"), py::arg("frf"), py::arg("f_min_hz") = 1.0,
      py::arg("f_max_hz") = 50.0,
      "Median relative error of the model against an FRF measured at (x, y).");

  py::class_<ScheduledObserverDesign, std::shared_ptr<ScheduledObserverDesign>>(
      m, "ScheduledObserverDesign", "Observer designs on a grid of positions, one state.")
      .def_readonly("grid_x", &ScheduledObserverDesign::grid_x)
      .def_readonly("grid_y", &ScheduledObserverDesign::grid_y)
      .def_property_readonly("num_designs",
                             [](const ScheduledObserverDesign& d) { return d.designs.size(); })
      .def(
          "run",
          [](const ScheduledObserverDesign& d, const Matrix& u, const Matrix& y,
             const Matrix& positions) {
            ScheduledObserverRuntime rt(d);
            return rt.run(u, y, positions);
          },
          py::arg("u"), py::arg("y"), py::arg("positions"),
          "Runs the scheduled observer over a record with its positions (N×2); returns [ẑ d̂].");
  m.def(
      "design_scheduled_observer",
      [](const PositionModel& model, const Vector& gx, const Vector& gy, const ObserverTuning& t,
         double ts) {
        return std::make_shared<ScheduledObserverDesign>(
            design_scheduled_observer([&](double x, double y) { return model.plant_at(x, y); }, gx,
                                      gy, DisturbanceModel::integrator(1), t, ts));
      },
      py::arg("model"), py::arg("grid_x"), py::arg("grid_y"), py::arg("tuning"), py::arg("ts"),
      "The augmented observer (random-walk disturbance) at every grid point of a PositionModel.");

  py::class_<ScanResult>(m, "ScanResult", "What poise scan found (docs/method.md §9).")
      .def_readonly("model", &ScanResult::model)
      .def_readonly("positions", &ScanResult::positions)
      .def_readonly("z", &ScanResult::z)
      .def_property_readonly("z_hat",
                             [](const ScanResult& r) {
                               py::dict d;
                               const char* names[] = {"rb", "fixed", "scheduled"};
                               for (size_t i = 0; i < r.z_hat.size() && i < 3; ++i)
                                 d[names[i]] = r.z_hat[i];
                               return d;
                             })
      .def_readonly("holdout_error", &ScanResult::holdout_error)
      .def_readonly("holdout_median", &ScanResult::holdout_median)
      .def_readonly("holdout_error_high", &ScanResult::holdout_error_high)
      .def_readonly("holdout_median_high", &ScanResult::holdout_median_high)
      .def_readonly("holdout_high_band_hz", &ScanResult::holdout_high_band_hz)
      .def_readonly("r", &ScanResult::r)
      .def_property_readonly("fixed", [](const ScanResult& r) { return *r.fixed; })
      .def_property_readonly("schedule",
                             [](const ScanResult& r) {
                               return std::const_pointer_cast<ScheduledObserverDesign>(r.schedule);
                             })
      .def(
          "summary", [](const ScanResult& r) { return json_to_python(scan_documents(r).summary); },
          "summary.json of poise scan as a dictionary (the moving.* keys, docs/formats.md).")
      .def(
          "data", [](const ScanResult& r) { return json_to_python(scan_documents(r).data); },
          "data.json of poise scan (the report's data).");
  m.def(
      "run_scan",
      [](bool quick, std::optional<std::string> config) {
        ScanOptions o = config ? scan_config_from_file(*config) : ScanOptions{};
        if (quick) o.base.make_quick();
        py::gil_scoped_release release;
        return run_scan(o);
      },
      py::kw_only(), py::arg("quick") = false, py::arg("config") = py::none(),
      "poise scan's chain: experiments at the grid and held-out positions, the position-dependent "
      "model, the fixed and scheduled observers, the moving scan and the stability check.");
}

}  // namespace poise::python
