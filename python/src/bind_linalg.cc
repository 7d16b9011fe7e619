// Python bindings of the linalg layer.
//
// solve_continuous_are / solve_discrete_are / solve_continuous_lyapunov /
// solve_discrete_lyapunov / solve_sylvester take scipy.linalg's arguments with scipy's meaning,
// so that `from poise import solve_continuous_are` replaces scipy's. solve_care / solve_dare
// return the full RiccatiResult. lqr / dlqr / lqe / dlqe follow python-control's signatures
// (also the (sys, Q, R) forms) and return result objects that unpack like python-control's
// tuples: K, S, E = poise.lqr(A, B, Q, R).
#include <optional>
#include <sstream>
#include <string>

#include "bindings.h"
#include "poise/core/error.h"
#include "poise/linalg/gains.h"
#include "poise/linalg/lyapunov.h"
#include "poise/linalg/riccati.h"

namespace poise::python {
namespace {

// np.atleast_2d(np.asarray(x, float)) with a clear error for complex or non-numeric input.
// A 2-D float64 ndarray (the common case) is copied straight from its buffer, whatever its
// strides, without the numpy calls of the general route (they cost more than a small solve).
Matrix as_matrix(const py::handle& obj, const char* name) {
  if (py::array_t<double>::check_(obj)) {
    const auto arr = py::reinterpret_borrow<py::array>(obj);
    constexpr auto kItem = static_cast<py::ssize_t>(sizeof(double));
    if (arr.ndim() == 2 && arr.strides(0) > 0 && arr.strides(1) > 0 &&
        arr.strides(0) % kItem == 0 && arr.strides(1) % kItem == 0) {
      using Strides = Eigen::Stride<Eigen::Dynamic, Eigen::Dynamic>;
      return Eigen::Map<const Matrix, 0, Strides>(
          static_cast<const double*>(arr.data()), arr.shape(0), arr.shape(1),
          Strides(arr.strides(1) / kItem, arr.strides(0) / kItem));
    }
  }
  py::module_ np = py::module_::import("numpy");
  py::array arr = np.attr("asarray")(obj);
  const char kind = arr.dtype().kind();
  if (kind == 'c') {
    throw InvalidArgument(std::string(name) +
                          ": expected a real array, got a complex one "
                          "(poise solves real equations)");
  }
  if (kind != 'f' && kind != 'i' && kind != 'u' && kind != 'b') {
    throw InvalidArgument(std::string(name) + ": expected a numeric array, got dtype '" +
                          std::string(py::str(arr.dtype())) + "'");
  }
  if (arr.ndim() > 2) {
    throw InvalidArgument(std::string(name) + ": expected at most 2 dimensions, got " +
                          std::to_string(arr.ndim()));
  }
  py::array_t<double, py::array::f_style | py::array::forcecast> a = np.attr("atleast_2d")(arr);
  const Index rows = a.shape(0), cols = a.shape(1);
  return Eigen::Map<const Matrix>(a.data(), rows, cols);
}

std::optional<Matrix> as_optional(const py::object& obj, const char* name) {
  if (obj.is_none()) return std::nullopt;
  return as_matrix(obj, name);
}

// python-control's (sys, Q, R[, N]) form: the first argument has A, B (and C) attributes.
bool is_system(const py::handle& obj) {
  return py::hasattr(obj, "A") && py::hasattr(obj, "B") && !py::isinstance<py::array>(obj);
}

std::string repr_result(const RiccatiResult& r) {
  std::ostringstream os;
  os << "RiccatiResult(status='" << to_string(r.status) << "', n=" << r.X.rows()
     << ", residual=" << r.residual << ", rcond=" << r.rcond;
  if (!r.message.empty()) os << ", message='" << r.message << "'";
  os << ")";
  return os.str();
}

// diagnostics = false for the X-only scipy-style functions: no closed-loop poles or fast-path
// rcond, which nobody sees there (RiccatiOptions::diagnostics; the status is the same).
RiccatiOptions make_options(bool balance, bool normalize_r, int newton_steps,
                            bool diagnostics = true) {
  RiccatiOptions o;
  o.balance = balance;
  o.normalize_r = normalize_r;
  o.newton_steps = newton_steps;
  o.diagnostics = diagnostics;
  return o;
}

// The gain functions parse (A, B, Q, R[, N]) or (sys, Q, R[, N]).
struct RegulatorArgs {
  Matrix A, B, Q, R;
  std::optional<Matrix> N;
};
RegulatorArgs regulator_args(const char* fname, const py::args& args, const py::kwargs& kw) {
  RegulatorArgs r;
  py::list a;
  for (auto x : args) a.append(x);
  std::size_t k = 0;
  if (!a.empty() && is_system(a[0])) {
    r.A = as_matrix(a[0].attr("A"), "A");
    r.B = as_matrix(a[0].attr("B"), "B");
    k = 1;
  } else {
    if (a.size() < 4) {
      throw InvalidArgument(std::string(fname) +
                            ": expected (A, B, Q, R[, N]) or (sys, Q, R[, N])");
    }
    r.A = as_matrix(a[0], "A");
    r.B = as_matrix(a[1], "B");
    k = 2;
  }
  if (a.size() < k + 2 || a.size() > k + 3) {
    throw InvalidArgument(std::string(fname) + ": expected (A, B, Q, R[, N]) or (sys, Q, R[, N])");
  }
  r.Q = as_matrix(a[k], "Q");
  r.R = as_matrix(a[k + 1], "R");
  if (a.size() == k + 3) r.N = as_matrix(a[k + 2], "N");
  for (auto item : kw) {
    const std::string key = py::str(item.first);
    if (key == "N" || key == "S") {
      r.N = as_optional(py::reinterpret_borrow<py::object>(item.second), "N");
    } else {
      throw InvalidArgument(std::string(fname) + ": unexpected keyword argument '" + key + "'");
    }
  }
  return r;
}

struct EstimatorArgs {
  Matrix A, G, C, QN, RN;
  std::optional<Matrix> NN;
};
EstimatorArgs estimator_args(const char* fname, const py::args& args, const py::kwargs& kw) {
  EstimatorArgs e;
  py::list a;
  for (auto x : args) a.append(x);
  std::size_t k = 0;
  const std::string usage =
      std::string(fname) + ": expected (A, G, C, QN, RN[, NN]) or (sys, QN, RN[, NN])";
  if (!a.empty() && is_system(a[0])) {
    // python-control: the process noise enters through the system's B (G = B).
    e.A = as_matrix(a[0].attr("A"), "A");
    e.G = as_matrix(a[0].attr("B"), "G");
    e.C = as_matrix(a[0].attr("C"), "C");
    k = 1;
  } else {
    if (a.size() < 5) throw InvalidArgument(usage);
    e.A = as_matrix(a[0], "A");
    e.G = as_matrix(a[1], "G");
    e.C = as_matrix(a[2], "C");
    k = 3;
  }
  if (a.size() < k + 2 || a.size() > k + 3) throw InvalidArgument(usage);
  e.QN = as_matrix(a[k], "QN");
  e.RN = as_matrix(a[k + 1], "RN");
  if (a.size() == k + 3) e.NN = as_matrix(a[k + 2], "NN");
  for (auto item : kw) {
    const std::string key = py::str(item.first);
    if (key == "NN") {
      e.NN = as_optional(py::reinterpret_borrow<py::object>(item.second), "NN");
    } else {
      throw InvalidArgument(std::string(fname) + ": unexpected keyword argument '" + key + "'");
    }
  }
  return e;
}

// solve_care or solve_dare.
using AreSolver = RiccatiResult (*)(const Matrix&, const Matrix&, const Matrix&, const Matrix&,
                                    const std::optional<Matrix>&, const std::optional<Matrix>&,
                                    const RiccatiOptions&);

// @p solve on the arguments (a, b, q, r, e, s) of the four ARE bindings, without the GIL.
RiccatiResult solve_are(AreSolver solve, const py::object& a, const py::object& b,
                        const py::object& q, const py::object& r, const py::object& e,
                        const py::object& s, const RiccatiOptions& options) {
  const Matrix A = as_matrix(a, "A"), B = as_matrix(b, "B"), Q = as_matrix(q, "Q"),
               R = as_matrix(r, "R");
  const auto E = as_optional(e, "E"), S = as_optional(s, "S");
  py::gil_scoped_release release;
  return solve(A, B, Q, R, E, S, options);
}

// The X-only scipy-style wrappers: poise's solve_continuous_are / solve_discrete_are (no
// diagnostics, the same exceptions) with scipy's `balanced`, which those take no option for.
Matrix solve_are_x(AreSolver solve, const char* who, const py::object& a, const py::object& b,
                   const py::object& q, const py::object& r, const py::object& e,
                   const py::object& s, bool balanced) {
  RiccatiResult res = solve_are(solve, a, b, q, r, e, s, make_options(balanced, true, 5, false));
  throw_unless_ok(res, who);
  return std::move(res.X);
}

}  // namespace

void bind_linalg(py::module_& m) {
  py::enum_<RiccatiStatus>(m, "RiccatiStatus", "How a Riccati solve ended.")
      .value("success", RiccatiStatus::kSuccess)
      .value("not_stabilizable", RiccatiStatus::kNotStabilizable)
      .value("eigenvalues_on_boundary", RiccatiStatus::kEigenvaluesOnBoundary)
      .value("singular_r", RiccatiStatus::kSingularR)
      .value("singular_u1", RiccatiStatus::kSingularU1)
      .value("ill_conditioned", RiccatiStatus::kIllConditioned)
      .value("lapack_failure", RiccatiStatus::kLapackFailure);

  py::class_<RiccatiResult>(m, "RiccatiResult",
                            "Outcome of solve_care / solve_dare: status, message, X, K, "
                            "closed_loop_poles, residual, rcond.")
      .def_property_readonly(
          "status", [](const RiccatiResult& r) { return std::string(to_string(r.status)); },
          "status as a string ('success', 'not stabilizable', ...)")
      .def_readonly("status_code", &RiccatiResult::status, "status as a RiccatiStatus")
      .def_readonly("message", &RiccatiResult::message)
      .def_readonly("X", &RiccatiResult::X, "n×n stabilizing solution (empty on failure)")
      .def_readonly("K", &RiccatiResult::K, "m×n gain")
      .def_readonly("closed_loop_poles", &RiccatiResult::closed_loop_poles)
      .def_readonly("residual", &RiccatiResult::residual, "relative residual (see riccati.h)")
      .def_readonly("rcond", &RiccatiResult::rcond, "reciprocal condition estimate of U1")
      .def_property_readonly("ok", &RiccatiResult::ok)
      .def("__bool__", &RiccatiResult::ok)
      .def("__repr__", &repr_result);

  const char* care_doc =
      "Solves A'XE + E'XA - (E'XB + S) R^-1 (B'XE + S') + Q = 0 and returns a RiccatiResult "
      "(never raises for data-dependent failures; see .status). ValueError for bad input.";
  const char* dare_doc =
      "Solves A'XA - E'XE - (A'XB + S)(R + B'XB)^-1 (B'XA + S') + Q = 0 and returns a "
      "RiccatiResult. ValueError for bad input.";
  m.def(
      "solve_care",
      [](const py::object& a, const py::object& b, const py::object& q, const py::object& r,
         const py::object& e, const py::object& s, bool balance, bool normalize_r,
         int newton_steps) {
        return solve_are(&solve_care, a, b, q, r, e, s,
                         make_options(balance, normalize_r, newton_steps));
      },
      py::arg("a"), py::arg("b"), py::arg("q"), py::arg("r"), py::arg("e") = py::none(),
      py::arg("s") = py::none(), py::arg("balance") = true, py::arg("normalize_r") = true,
      py::arg("newton_steps") = 5, care_doc);
  m.def(
      "solve_dare",
      [](const py::object& a, const py::object& b, const py::object& q, const py::object& r,
         const py::object& e, const py::object& s, bool balance, bool normalize_r,
         int newton_steps) {
        return solve_are(&solve_dare, a, b, q, r, e, s,
                         make_options(balance, normalize_r, newton_steps));
      },
      py::arg("a"), py::arg("b"), py::arg("q"), py::arg("r"), py::arg("e") = py::none(),
      py::arg("s") = py::none(), py::arg("balance") = true, py::arg("normalize_r") = true,
      py::arg("newton_steps") = 5, dare_doc);

  // scipy.linalg-compatible: X only, raise on failure. `balanced` as in scipy.
  m.def(
      "solve_continuous_are",
      [](const py::object& a, const py::object& b, const py::object& q, const py::object& r,
         const py::object& e, const py::object& s, bool balanced) {
        return solve_are_x(&solve_care, "solve_continuous_are", a, b, q, r, e, s, balanced);
      },
      py::arg("a"), py::arg("b"), py::arg("q"), py::arg("r"), py::arg("e") = py::none(),
      py::arg("s") = py::none(), py::arg("balanced") = true,
      "scipy.linalg.solve_continuous_are with poise's solver: returns the stabilizing X of "
      "A'XE + E'XA - (E'XB + S) R^-1 (B'XE + S') + Q = 0; raises NotStabilizableError or "
      "RiccatiError.");
  m.def(
      "solve_discrete_are",
      [](const py::object& a, const py::object& b, const py::object& q, const py::object& r,
         const py::object& e, const py::object& s, bool balanced) {
        return solve_are_x(&solve_dare, "solve_discrete_are", a, b, q, r, e, s, balanced);
      },
      py::arg("a"), py::arg("b"), py::arg("q"), py::arg("r"), py::arg("e") = py::none(),
      py::arg("s") = py::none(), py::arg("balanced") = true,
      "scipy.linalg.solve_discrete_are with poise's solver: returns the stabilizing X of "
      "A'XA - E'XE - (A'XB + S)(R + B'XB)^-1 (B'XA + S') + Q = 0; raises "
      "NotStabilizableError or RiccatiError.");

  // scipy.linalg's Lyapunov/Sylvester conventions.
  m.def(
      "solve_continuous_lyapunov",
      [](const py::object& a, const py::object& q) {
        return solve_continuous_lyapunov(as_matrix(a, "A"), -as_matrix(q, "Q"));
      },
      py::arg("a"), py::arg("q"),
      "X with A X + X A' = Q (scipy.linalg's convention; Q symmetric).");
  m.def(
      "solve_discrete_lyapunov",
      [](const py::object& a, const py::object& q) {
        return solve_discrete_lyapunov(as_matrix(a, "A"), as_matrix(q, "Q"));
      },
      py::arg("a"), py::arg("q"), "X with A X A' - X + Q = 0 (scipy.linalg's convention).");
  m.def(
      "solve_sylvester",
      [](const py::object& a, const py::object& b, const py::object& q) {
        return solve_sylvester(as_matrix(a, "A"), as_matrix(b, "B"), as_matrix(q, "Q"));
      },
      py::arg("a"), py::arg("b"), py::arg("q"), "X with A X + X B = Q.");

  // Gains, python-control style.
  py::class_<GainResult>(m, "GainResult",
                         "Gain, Riccati solution and closed-loop eigenvalues; unpacks as "
                         "python-control's (K, S, E) (lqe: (L, P, E)).")
      .def_readonly("K", &GainResult::K)
      .def_property_readonly(
          "L", [](const GainResult& g) { return g.K; }, "alias of K (lqe)")
      .def_readonly("X", &GainResult::X)
      .def_property_readonly(
          "S", [](const GainResult& g) { return g.X; }, "alias of X")
      .def_property_readonly(
          "P", [](const GainResult& g) { return g.X; }, "alias of X (lqe)")
      .def_readonly("poles", &GainResult::poles)
      .def_property_readonly(
          "E", [](const GainResult& g) { return g.poles; }, "alias of poles")
      .def_readonly("riccati", &GainResult::riccati)
      .def("__len__", [](const GainResult&) { return 3; })
      .def("__getitem__",
           [](const GainResult& g, int i) -> py::object {
             if (i < 0) i += 3;
             if (i == 0) return py::cast(g.K);
             if (i == 1) return py::cast(g.X);
             if (i == 2) return py::cast(g.poles);
             throw py::index_error("GainResult has 3 items (K, S, E)");
           })
      .def("__iter__",
           [](const GainResult& g) { return py::iter(py::make_tuple(g.K, g.X, g.poles)); });

  py::class_<DiscreteKalmanResult>(
      m, "DiscreteKalmanResult",
      "dlqe result: predictor gain L, current-estimator gain M, a-priori covariance P, "
      "a-posteriori Z, poles; unpacks as python-control's (L, P, E).")
      .def_readonly("L", &DiscreteKalmanResult::L)
      .def_readonly("M", &DiscreteKalmanResult::M)
      .def_readonly("P", &DiscreteKalmanResult::P)
      .def_readonly("Z", &DiscreteKalmanResult::Z)
      .def_readonly("poles", &DiscreteKalmanResult::poles)
      .def_property_readonly("E", [](const DiscreteKalmanResult& k) { return k.poles; })
      .def_readonly("riccati", &DiscreteKalmanResult::riccati)
      .def("__len__", [](const DiscreteKalmanResult&) { return 3; })
      .def("__getitem__",
           [](const DiscreteKalmanResult& k, int i) -> py::object {
             if (i < 0) i += 3;
             if (i == 0) return py::cast(k.L);
             if (i == 1) return py::cast(k.P);
             if (i == 2) return py::cast(k.poles);
             throw py::index_error("DiscreteKalmanResult has 3 items (L, P, E)");
           })
      .def("__iter__", [](const DiscreteKalmanResult& k) {
        return py::iter(py::make_tuple(k.L, k.P, k.poles));
      });

  m.def(
      "lqr",
      [](const py::args& args, const py::kwargs& kw) {
        const RegulatorArgs r = regulator_args("lqr", args, kw);
        return lqr(r.A, r.B, r.Q, r.R, r.N);
      },
      "lqr(A, B, Q, R[, N]) or lqr(sys, Q, R[, N]): continuous LQR, u = -K x; returns "
      "GainResult (K, S, E).");
  m.def(
      "dlqr",
      [](const py::args& args, const py::kwargs& kw) {
        const RegulatorArgs r = regulator_args("dlqr", args, kw);
        return dlqr(r.A, r.B, r.Q, r.R, r.N);
      },
      "dlqr(A, B, Q, R[, N]) or dlqr(sys, Q, R[, N]): discrete LQR; returns GainResult "
      "(K, S, E).");
  m.def(
      "lqe",
      [](const py::args& args, const py::kwargs& kw) {
        const EstimatorArgs e = estimator_args("lqe", args, kw);
        return lqe(e.A, e.G, e.C, e.QN, e.RN, e.NN);
      },
      "lqe(A, G, C, QN, RN[, NN]) or lqe(sys, QN, RN[, NN]): Kalman-Bucy gain L; returns "
      "GainResult (L, P, E).");
  m.def(
      "dlqe",
      [](const py::args& args, const py::kwargs& kw) {
        const EstimatorArgs e = estimator_args("dlqe", args, kw);
        return dlqe(e.A, e.G, e.C, e.QN, e.RN, e.NN);
      },
      "dlqe(A, G, C, QN, RN[, NN]) or dlqe(sys, QN, RN[, NN]): discrete Kalman gains "
      "(predictor L, current estimator M); returns DiscreteKalmanResult (L, P, E).");
}

}  // namespace poise::python
