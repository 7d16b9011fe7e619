// Python bindings of the pipeline layer: the measured-data chain (poise auto) on records given
// from Python, its typed result, and its documents (the summary.json dictionary) and files.
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "bindings.h"
#include "poise/core/error.h"
#include "poise/io/auto_output.h"
#include "poise/pipeline/auto.h"

namespace poise::python {
namespace {

// A result that keeps the records it was computed from, for its documents.
struct PyAutoResult {
  AutoResult result;
  std::vector<NamedRecord> records;
};

py::dict selection_dict(const RSelection& s) {
  const size_t n = s.points.size();
  py::array_t<double> r(n), crit(n), dist(n), noise(n), rms(n);
  py::list ok;
  for (size_t i = 0; i < n; ++i) {
    const RScorePoint& p = s.points[i];
    const double nan = std::numeric_limits<double>::quiet_NaN();
    r.mutable_at(i) = p.r;
    crit.mutable_at(i) = p.ok ? p.criterion : nan;
    dist.mutable_at(i) = p.ok && s.criterion == "budget" ? p.disturbance_rms : nan;
    noise.mutable_at(i) = p.ok && s.criterion == "budget" ? p.noise_rms : nan;
    rms.mutable_at(i) = p.ok ? p.rms_ez : nan;
    ok.append(p.ok);
  }
  py::dict d;
  d["r"] = r;
  d["criterion"] = crit;
  d["disturbance_rms"] = dist;
  d["noise_rms"] = noise;
  d["rms_ez"] = rms;
  d["ok"] = ok;
  d["criterion_kind"] = s.criterion;
  d["budget_record"] = s.budget_record;
  d["records"] = s.records;
  d["chosen_r"] = s.r;
  d["noise_matched_r"] = s.r_noise_matched;
  d["at_edge"] = s.at_edge;
  return d;
}

py::dict als_dict(const AutoAls& a) {
  py::dict d;
  d["ran"] = a.ran;
  d["reason"] = a.reason;
  d["records"] = a.records;
  d["q_records"] = a.q_records;
  d["estimate"] = a.estimate;
  d["designed_whiteness"] = a.designed_whiteness;
  d["whiteness"] = a.whiteness;
  if (a.ran) d["redesigned"] = a.redesigned;
  d["predicted_std_ez"] = a.predicted_std_ez;
  d["measured_std_ez"] = a.measured_std_ez;
  d["z_records"] = a.z_records;
  return d;
}

}  // namespace

py::object json_to_python(const nlohmann::json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}

void bind_pipeline(py::module_& m) {
  py::class_<PyAutoResult>(m, "AutoResult",
                           "What poise auto found from the records alone (docs/method.md §7).")
      .def_property_readonly("frf", [](const PyAutoResult& a) { return a.result.frf; })
      .def_property_readonly("p1", [](const PyAutoResult& a) { return a.result.p1; })
      .def_property_readonly("p2", [](const PyAutoResult& a) { return a.result.p2; })
      .def_property_readonly("rigid_rank",
                             [](const PyAutoResult& a) { return a.result.p1.report.rigid_rank; })
      .def_property_readonly("modes",
                             [](const PyAutoResult& a) { return a.result.order.chosen_modes; })
      .def_property_readonly("order_decision",
                             [](const PyAutoResult& a) { return a.result.order.decision; })
      .def_property_readonly("noise_m", [](const PyAutoResult& a) { return a.result.noise_m; })
      .def_property_readonly("noise_source",
                             [](const PyAutoResult& a) { return a.result.noise_source; })
      .def_property_readonly("r_p1",
                             [](const PyAutoResult& a) { return selection_dict(a.result.r_p1); })
      .def_property_readonly("r_p2",
                             [](const PyAutoResult& a) { return selection_dict(a.result.r_p2); })
      .def_property_readonly("observer_p1",
                             [](const PyAutoResult& a) { return a.result.observer_p1; })
      .def_property_readonly("observer_p2",
                             [](const PyAutoResult& a) { return a.result.observer_p2; })
      .def_property_readonly("T", [](const PyAutoResult& a) { return a.result.T; })
      .def_property_readonly("als_p1",
                             [](const PyAutoResult& a) { return als_dict(a.result.als_p1); })
      .def_property_readonly("als_p2",
                             [](const PyAutoResult& a) { return als_dict(a.result.als_p2); })
      .def_property_readonly("warnings", [](const PyAutoResult& a) { return a.result.warnings; })
      .def(
          "summary",
          [](const PyAutoResult& a) {
            return json_to_python(auto_documents(a.result, a.records).summary);
          },
          "summary.json of poise auto as a dictionary (keys: docs/formats.md).")
      .def(
          "write",
          [](const PyAutoResult& a, const std::string& dir) {
            write_auto_outputs(dir, a.result, auto_documents(a.result, a.records));
          },
          py::arg("out"),
          "Writes the files of poise auto into the folder @p out (each file whole).");

  m.def(
      "run_auto",
      [](const std::vector<TimeRecord>& records, std::optional<std::vector<std::string>> names,
         std::optional<Index> modes, Index max_modes, std::optional<Index> rigid_rank,
         std::optional<Vector> noise, std::optional<double> r, double r_decades,
         Index r_points_per_decade, double q, double q_s, Index transient_periods, bool als,
         Index als_lags, Index whiteness_lags) {
        PyAutoResult out;
        if (names && names->size() != records.size())
          throw InvalidArgument("run_auto: names: expected one per record (" +
                                std::to_string(records.size()) + "), got " +
                                std::to_string(names->size()));
        for (size_t i = 0; i < records.size(); ++i)
          out.records.push_back(
              {names ? (*names)[i] : "record_" + std::to_string(i + 1), records[i]});
        AutoOptions o;
        o.modes = modes;
        o.order.max_modes = max_modes;
        o.rigid_rank = rigid_rank;
        if (noise) o.noise_m = *noise;
        o.r = r;
        o.r_decades = r_decades;
        o.r_points_per_decade = r_points_per_decade;
        o.q = q;
        o.q_s = q_s;
        o.frf.transient_periods = transient_periods;
        o.als = als;
        o.als_options.lags = als_lags;
        o.als_options.whiteness_lags = whiteness_lags;
        {
          py::gil_scoped_release release;
          out.result = run_auto(out.records, o);
        }
        return out;
      },
      py::arg("records"), py::arg("names") = py::none(), py::kw_only(),
      py::arg("modes") = py::none(), py::arg("max_modes") = 0, py::arg("rigid_rank") = py::none(),
      py::arg("noise") = py::none(), py::arg("r") = py::none(), py::arg("r_decades") = 5.0,
      py::arg("r_points_per_decade") = 2, py::arg("q") = 1.0, py::arg("q_s") = 1e-8,
      py::arg("transient_periods") = 1, py::arg("als") = true, py::arg("als_lags") = 50,
      py::arg("whiteness_lags") = 20,
      "The measured-data chain of poise auto on closed-loop records (TimeRecord, one periodic "
      "record per input of [u; d] at least): FRF, P1 and P2 with the rigid-body rank and the "
      "number of modes from the data, the noise and r from the records, validation, and the noise "
      "from the innovations (als_p1, als_p2). Options as poise auto's; returns an AutoResult.");
}

}  // namespace poise::python
