// A controller checked against a measured FRF (see frf_check.h).
#include "poise/control/frf_check.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "poise/core/discretize.h"
#include "poise/core/error.h"
#include "poise/core/format.h"
#include "poise/core/frf.h"

extern "C" void dgebal_(const char* job, const int* n, double* a, const int* lda, int* ilo,
                        int* ihi, double* scale, int* info, std::size_t);

namespace poise {

void FrfCheckOptions::validate() const {
  POISE_THROW_UNLESS(
      std::isfinite(indentation) && indentation > 0 && indentation < 0.1,
      "frf check: indentation: expected 0 < ε < 0.1, got " + format_number(indentation));
  POISE_THROW_UNLESS(
      std::isfinite(circle_tolerance) && circle_tolerance >= 0 && circle_tolerance < indentation,
      "frf check: circle_tolerance: expected 0 ≤ tolerance < indentation, got " +
          format_number(circle_tolerance));
  POISE_THROW_UNLESS(segment_points >= 8, "frf check: segment_points: expected ≥ 8");
  POISE_THROW_UNLESS(std::isfinite(direction_below) && direction_below >= 0,
                     "frf check: direction_below: expected ≥ 0");
}

namespace {

// G(z) = C (zI − A)⁻¹ B + D at a complex z.
CMatrix evaluate_at(const StateSpace& g, Complex z) {
  const Index n = g.num_states();
  const CMatrix D = g.D().cast<Complex>();
  if (n == 0) return D;
  const CMatrix M = z * CMatrix::Identity(n, n) - g.A().cast<Complex>();
  return g.C().cast<Complex>() * M.partialPivLu().solve(g.B().cast<Complex>()) + D;
}

// The system in balanced coordinates, T⁻¹AT, T⁻¹B, CT with T diagonal (LAPACK dgebal, scaling
// only): a controller's states mix metres, newtons and their integrals, and without balancing
// the eigenvalues of its integrators at z = 1 split by 1e-3 (EigenSolver does not balance).
StateSpace balanced(const StateSpace& g) {
  const Index n = g.num_states();
  if (n == 0) return g;
  Matrix Ab = g.A();
  Vector scale = Vector::Ones(n);
  const int ni = static_cast<int>(n);
  int ilo = 0, ihi = 0, info = 0;
  dgebal_("S", &ni, Ab.data(), &ni, &ilo, &ihi, scale.data(), &info, 1);
  const bool consistent =
      info == 0 && scale.allFinite() && (scale.array() > 0.0).all() &&
      (Ab - scale.cwiseInverse().asDiagonal() * g.A() * scale.asDiagonal()).cwiseAbs().maxCoeff() <=
          1e-12 * std::max(Ab.cwiseAbs().maxCoeff(), std::numeric_limits<double>::min());
  if (!consistent) return g;
  return StateSpace(Ab, scale.cwiseInverse().asDiagonal() * g.B(), g.C() * scale.asDiagonal(),
                    g.D(), g.ts(), g.inputs(), g.outputs());
}

// The indices of the channels of group @p group.
std::vector<Index> group_indices(const std::vector<Channel>& ch, const char* group) {
  std::vector<Index> out;
  for (size_t i = 0; i < ch.size(); ++i)
    if (ch[i].group == group) out.push_back(static_cast<Index>(i));
  return out;
}

// The rows @p r and columns @p c of @p m.
template <class M>
M pick(const M& m, const std::vector<Index>& r, const std::vector<Index>& c) {
  M out(static_cast<Index>(r.size()), static_cast<Index>(c.size()));
  for (size_t i = 0; i < r.size(); ++i)
    for (size_t j = 0; j < c.size(); ++j)
      out(static_cast<Index>(i), static_cast<Index>(j)) = m(r[i], c[j]);
  return out;
}

// One point of the contour: its angle θ and det(I + L) there.
struct ContourPoint {
  double theta;
  Complex det;
};

// Counts the eigenvalues of @p A outside the contour (|z| > r(θ) + tol, r(θ) the contour's
// radius at the pole's angle) and those on the unit circle or between it and the contour
// (inside the contour: a multiple pole at z = 1 splits by eps^(1/k) in floating point).
template <class Radius>
void count_poles(const Matrix& A, double tol, const Radius& radius, Index& outside, Index& circle) {
  outside = circle = 0;
  if (A.rows() == 0) return;
  const CVector ev = A.eigenvalues();
  for (Index i = 0; i < ev.size(); ++i) {
    const double r = std::abs(ev(i));
    if (r > radius(std::abs(std::arg(ev(i)))) + tol)
      ++outside;
    else if (r >= 1.0 - tol)
      ++circle;
  }
}

}  // namespace

FrfLoopCheck check_loop_on_frf(const FrfEstimate& est, const StateSpace& controller,
                               const StandardPlant* model, const FrfCheckOptions& o) {
  o.validate();
  const std::string &fn = o.frf_name, &cn = o.controller_name;
  POISE_THROW_UNLESS(controller.is_discrete(), cn + ": expected a discrete controller (ts > 0)");
  const std::vector<Index> ky = controller.input_indices("y"), ku = controller.output_indices("u");
  POISE_THROW_UNLESS(!ky.empty() && !ku.empty(),
                     cn + ": expected sensor inputs (group y) and actuator outputs (group u)");
  const StateSpace K = balanced(controller.subsystem(ky, ku));
  const Index ny = static_cast<Index>(ky.size()), nu = static_cast<Index>(ku.size());
  const FrfData& F = est.frf;
  const std::vector<Index> fu = group_indices(F.inputs(), "u"),
                           fy = group_indices(F.outputs(), "y");
  POISE_THROW_UNLESS(static_cast<Index>(fu.size()) == nu && static_cast<Index>(fy.size()) == ny,
                     fn + ": the FRF has " + std::to_string(fu.size()) +
                         " actuator inputs (u) and " + std::to_string(fy.size()) +
                         " sensor outputs (y), " + cn + " has " + std::to_string(ny) +
                         " sensor inputs (y) and " + std::to_string(nu) + " actuator outputs (u)");
  const double ts = K.ts(), fs = 1.0 / ts;
  const bool measured_inputs = est.input_kind == InputKind::kMeasured;
  if (est.fs_hz > 0 && !measured_inputs)
    POISE_THROW_UNLESS(std::abs(est.fs_hz * ts - 1.0) <= 1e-9,
                       fn + ": measured at " + format_number(est.fs_hz) + " Hz, " + cn +
                           " runs at " + format_number(fs) + " Hz");
  const Index nl = F.num_frequencies();
  POISE_THROW_UNLESS(nl >= 2, fn + ": expected at least two lines, got " + std::to_string(nl));
  const Vector& f = F.freq_hz();
  POISE_THROW_UNLESS(f(0) > 0 && f(nl - 1) < 0.5 * fs,
                     fn + ": expected lines in (0, " + format_number(0.5 * fs) + ") Hz (" + cn +
                         "'s Nyquist frequency), got " + format_number(f(0)) + " … " +
                         format_number(f(nl - 1)) + " Hz");
  StateSpace Pm;
  if (model) {
    const StateSpace pd =
        model->system().is_discrete() ? model->system() : c2d(model->system(), ts);
    POISE_THROW_UNLESS(!pd.is_discrete() || std::abs(pd.ts() - ts) <= 1e-12 * ts,
                       "model: sample time " + format_number(pd.ts()) + " s, " + cn + " runs at " +
                           format_number(ts) + " s");
    Pm = balanced(pd.select("u", "y"));
    POISE_THROW_UNLESS(Pm.num_inputs() == nu && Pm.num_outputs() == ny,
                       "model: " + std::to_string(Pm.num_inputs()) + " actuators and " +
                           std::to_string(Pm.num_outputs()) + " sensors, " + cn + " has " +
                           std::to_string(nu) + " and " + std::to_string(ny));
  }

  FrfLoopCheck res;
  res.band_low_hz = f(0);
  res.band_high_hz = f(nl - 1);
  res.outside_band = model ? "model" : "mass line";

  // The plant and the controller on the lines (the ZOH equivalent of a continuous FRF).
  std::vector<CMatrix> Pl(static_cast<size_t>(nl)), Kl(static_cast<size_t>(nl));
  std::vector<Matrix> Rl;
  res.has_bounds = F.has_covariance() && est.radius_factor > 0;
  const FrfData Kf = frequency_response(K, f);
  for (Index k = 0; k < nl; ++k) {
    const double th = 2 * M_PI * f(k) * ts;
    const Complex hold =
        measured_inputs ? (1.0 - std::exp(Complex(0, -th))) / Complex(0, th) : Complex(1.0);
    Pl[static_cast<size_t>(k)] = pick(F.at(k), fy, fu) * hold;
    Kl[static_cast<size_t>(k)] = Kf.at(k);
    if (res.has_bounds) Rl.push_back(pick(est.bound(k), fy, fu) * std::abs(hold));
  }
  loop_margins(Pl, Kl, f, res.margins);
  res.direction_reported = res.margins.modulus_margin_output < o.direction_below;

  // Worst case over the bounds, the larger of two lower bounds (‖ΔP‖₂ ≤ ‖R‖₂):
  //   additive (Weyl)  σ_min(I − K(P̂ + ΔP)) ≥ σ_min(I − K P̂) − ‖K‖₂‖R‖₂,
  //   multiplicative   I − K(P̂ + ΔP) = (I − K P̂)(I − Q ΔP), Q = (I − K P̂)⁻¹K, so
  //                    σ_min ≥ σ_min(I − K P̂)(1 − ‖Q‖₂‖R‖₂);
  // at the output I − (P̂ + ΔP)K = (I − ΔP Q')(I − P̂K) with Q' = K(I − P̂K)⁻¹ = Q.
  // The first is tight where the loop gain is low, the second where it is high.
  if (res.has_bounds) {
    res.worst_sigma_input.resize(nl);
    res.worst_sigma_output.resize(nl);
    res.worst_input = res.worst_output = std::numeric_limits<double>::infinity();
    for (Index k = 0; k < nl; ++k) {
      const size_t kk = static_cast<size_t>(k);
      const double nk = Eigen::JacobiSVD<CMatrix>(Kl[kk]).singularValues()(0);
      const double nr = Rl[kk].size() ? Eigen::JacobiSVD<Matrix>(Rl[kk]).singularValues()(0) : 0;
      const CMatrix Q = (CMatrix::Identity(nu, nu) - Kl[kk] * Pl[kk]).partialPivLu().solve(Kl[kk]);
      const double nq = Eigen::JacobiSVD<CMatrix>(Q).singularValues()(0);
      const double si = 1.0 / res.margins.sensitivity_max(k);
      const double so = 1.0 / res.margins.sensitivity_output_max(k);
      const double wi = std::max({0.0, si - nk * nr, si * (1.0 - nq * nr)});
      const double wo = std::max({0.0, so - nk * nr, so * (1.0 - nq * nr)});
      res.worst_sigma_input(k) = wi;
      res.worst_sigma_output(k) = wo;
      if (wi < res.worst_input) {
        res.worst_input = wi;
        res.worst_input_hz = f(k);
      }
      if (wo < res.worst_output) {
        res.worst_output = wo;
        res.worst_output_hz = f(k);
      }
    }
  }

  // The contour z(θ) = r(θ) e^{jθ}, θ ∈ [0, π]: r(θ) = 1 + ε₀ (1 − θ/θ₁)² below the lowest
  // line θ₁ (the outward indentation around z = 1), the unit circle elsewhere.
  const double th1 = 2 * M_PI * f(0) * ts, thN = 2 * M_PI * f(nl - 1) * ts;
  const double eps0 = std::min(o.indentation, 0.25 * th1);
  const auto radius = [&](double th) {
    return th < th1 ? 1.0 + eps0 * std::pow(1.0 - th / th1, 2) : 1.0;
  };

  // The open-loop poles outside the contour: the controller's and the model's.
  Index kc = 0, pc = 0;
  count_poles(K.A(), o.circle_tolerance, radius, res.controller_unstable_poles, kc);
  if (model) count_poles(Pm.A(), o.circle_tolerance, radius, res.plant_unstable_poles, pc);
  res.circle_poles = kc + pc;
  res.notes.push_back("open-loop poles outside the unit circle: " +
                      std::to_string(res.controller_unstable_poles) + " of the controller, " +
                      (model ? std::to_string(res.plant_unstable_poles) + " of the model"
                             : std::string("none of the plant assumed (no model)")) +
                      "; poles on the unit circle (" + std::to_string(kc) + " of the controller" +
                      (model ? ", " + std::to_string(pc) + " of the model"
                             : std::string(", the plant's rigid-body poles")) +
                      ") lie inside the contour, indented outward around z = 1");
  res.notes.push_back(
      model ? "outside " + format_number(f(0), 4) + " … " + format_number(f(nl - 1), 4) +
                  " Hz the plant is the model's"
            : "outside " + format_number(f(0), 4) + " … " + format_number(f(nl - 1), 4) +
                  " Hz the plant is the mass line of the edge lines (no model): resonances "
                  "above the band are not seen");

  const CMatrix In = CMatrix::Identity(nu, nu);
  // The mass line of an edge line: the real coefficient M̂ = Re(P̂(f_e)/h(e^{jθ_e})) times
  // h(z) = (z + 1)/(z − 1)², the ZOH equivalent of 1/s² (real, so the contour's mirror holds).
  const auto h = [](Complex z) { return (z + 1.0) / ((z - 1.0) * (z - 1.0)); };
  const auto mass_line = [&](Index edge) {
    const double th = 2 * M_PI * f(edge) * ts;
    return CMatrix((Pl[static_cast<size_t>(edge)] / h(std::polar(1.0, th))).real().cast<Complex>());
  };
  const CMatrix M_low = mass_line(0), M_high = mass_line(nl - 1);
  const auto det_at = [&](double th, bool low) {
    const Complex z = std::polar(low ? radius(th) : 1.0, th);
    const CMatrix P = model ? evaluate_at(Pm, z) : CMatrix((low ? M_low : M_high) * h(z));
    return (In - evaluate_at(K, z) * P).determinant();
  };
  std::vector<ContourPoint> pts;
  bool refined_ok = true;
  // A model's segment [a, b], refined by bisection until no step exceeds π/8.
  const auto segment = [&](const std::vector<double>& grid, bool low) {
    std::vector<ContourPoint> s;
    for (double th : grid) s.push_back({th, det_at(th, low)});
    std::vector<ContourPoint> out = {s.front()};
    for (size_t i = 1; i < s.size(); ++i) {
      std::vector<ContourPoint> stack = {s[i]};
      int guard = 0;
      while (!stack.empty()) {
        const ContourPoint& a = out.back();
        const ContourPoint b = stack.back();
        const double step = std::abs(std::arg(b.det / a.det));
        if (step > M_PI / 8 && b.theta - a.theta > 1e-12 * (1 + a.theta) && guard < 20000) {
          const double m = 0.5 * (a.theta + b.theta);
          stack.push_back({m, det_at(m, low)});
          ++guard;
          continue;
        }
        if (step > M_PI / 4) refined_ok = false;
        out.push_back(b);
        stack.pop_back();
      }
    }
    return out;
  };
  // Below the lowest line: θ = 0, then log-spaced up to θ₁.
  {
    std::vector<double> g = {0.0};
    const double a = std::log(eps0 * 1e-3), b = std::log(th1);
    for (Index i = 0; i < o.segment_points; ++i)
      g.push_back(std::exp(a + (b - a) * static_cast<double>(i) /
                                   static_cast<double>(o.segment_points - 1)));
    for (const ContourPoint& p : segment(g, true)) pts.push_back(p);
  }
  const size_t first_line = pts.size();
  for (Index k = 0; k < nl; ++k) {
    const size_t kk = static_cast<size_t>(k);
    pts.push_back({2 * M_PI * f(k) * ts, (In - Kl[kk] * Pl[kk]).determinant()});
  }
  const size_t last_line = pts.size() - 1;
  {
    std::vector<double> g;
    const double a = std::log(thN), b = std::log(M_PI);
    for (Index i = 0; i < o.segment_points; ++i)
      g.push_back(std::exp(a + (b - a) * static_cast<double>(i) /
                                   static_cast<double>(o.segment_points - 1)));
    g.back() = M_PI;
    for (const ContourPoint& p : segment(g, false)) pts.push_back(p);
  }

  // Unwrap: Δarg over θ ∈ [0, π], the steps on and next to the lines checked.
  double total = 0.0;
  bool finite = true;
  for (size_t i = 1; i < pts.size(); ++i) {
    const Complex a = pts[i - 1].det, b = pts[i].det;
    if (!(std::isfinite(std::abs(a)) && std::isfinite(std::abs(b))) || std::abs(a) == 0 ||
        std::abs(b) == 0) {
      finite = false;
      continue;
    }
    const double step = std::arg(b / a);
    total += step;
    if (i >= first_line && i <= last_line + 1 && std::abs(step) > res.largest_step_rad) {
      res.largest_step_rad = std::abs(step);
      res.largest_step_hz = pts[std::min(i, last_line)].theta / (2 * M_PI * ts);
    }
  }
  const double turns = total / M_PI;
  res.winding = static_cast<Index>(std::llround(turns));
  res.resolved = finite && refined_ok && res.largest_step_rad <= 0.75 * M_PI &&
                 std::abs(turns - static_cast<double>(res.winding)) < 0.1;
  const Index n_ol = res.controller_unstable_poles + res.plant_unstable_poles;
  res.closed_loop_unstable = n_ol - res.winding;
  if (res.resolved && res.closed_loop_unstable < 0) res.resolved = false;
  res.stable = res.resolved && res.closed_loop_unstable == 0;
  if (!res.resolved) {
    res.message = "unresolved: ";
    if (!finite)
      res.message += "det(I + L) is zero or infinite on the contour";
    else if (res.largest_step_rad > 0.75 * M_PI)
      res.message += "the phase of det(I + L) turns by " +
                     format_number(res.largest_step_rad * 180 / M_PI, 3) +
                     "° between two lines near " + format_number(res.largest_step_hz, 4) +
                     " Hz: the lines are too sparse there for the Nyquist criterion";
    else if (!refined_ok)
      res.message += "the model's segment could not be refined (a pole of the loop on the contour)";
    else
      res.message += "the winding " + format_number(turns, 3) +
                     " is not an integer, or the count " + std::to_string(n_ol) + " − " +
                     std::to_string(res.winding) + " is negative";
  } else if (res.stable) {
    res.message = "stable: det(I + L) winds " + std::to_string(res.winding) +
                  " times about 0, as many as the open-loop poles outside the unit circle";
  } else {
    res.message = "unstable: " + std::to_string(res.closed_loop_unstable) +
                  " closed-loop pole(s) outside the unit circle (" + std::to_string(n_ol) +
                  " open-loop, winding " + std::to_string(res.winding) + ")";
  }
  return res;
}

}  // namespace poise
