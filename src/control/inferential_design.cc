// The inferential loop's designed controllers and the sized d̂ compensation (see
// inferential_design.h).
#include "poise/control/inferential_design.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "poise/core/discretize.h"
#include "poise/core/error.h"
#include "poise/core/format.h"
#include "poise/core/frf.h"

namespace poise {

void InferentialDesignSpec::validate() const {
  POISE_THROW_UNLESS(std::isfinite(target_hz) && target_hz > 0,
                     "design.target_hz: expected > 0, got " + format_number(target_hz));
  POISE_THROW_UNLESS(std::isfinite(above_hz) && above_hz > target_hz,
                     "design.above_hz: expected above target_hz (" + format_number(target_hz) +
                         " Hz), got " + format_number(above_hz));
  POISE_THROW_UNLESS(std::isfinite(low_hz) && low_hz >= 0 && low_hz < target_hz,
                     "design.low_hz: expected in [0, target_hz), got " + format_number(low_hz));
  POISE_THROW_UNLESS(std::isfinite(target_ratio) && target_ratio > 0,
                     "design.target_ratio: expected > 0, got " + format_number(target_ratio));
  POISE_THROW_UNLESS(
      std::isfinite(modulus_margin) && modulus_margin > 0 && modulus_margin < 1,
      "design.modulus_margin: expected in (0, 1), got " + format_number(modulus_margin));
  POISE_THROW_UNLESS(margin_points >= 50,
                     "design.margin_points: expected ≥ 50, got " + std::to_string(margin_points));
  POISE_THROW_UNLESS(max_evaluations >= 1, "design.max_evaluations: expected ≥ 1, got " +
                                               std::to_string(max_evaluations));
  POISE_THROW_UNLESS(
      std::isfinite(compensation_margin) && compensation_margin > 0 && compensation_margin < 1,
      "design.compensation_margin: expected in (0, 1), got " + format_number(compensation_margin));
  for (double f : compensation_hz)
    POISE_THROW_UNLESS(std::isfinite(f) && f > 0,
                       "design.compensation_hz: expected corners > 0, got " + format_number(f));
}

std::string design_status_name(DesignStatus s) {
  return s == DesignStatus::kMet ? "met" : "not met";
}

DofFeedback shaped_feedback(const DofFeedback& baseline,
                            const std::array<DofControllerShape, 3>& shapes, const Vector& masses) {
  baseline.validate();
  POISE_THROW_UNLESS(masses.size() == 3, "masses: expected 3 entries (heave, roll, pitch)");
  DofFeedback fb = baseline;
  for (size_t j = 0; j < 3; ++j)
    fb.controllers[j] =
        discrete_dof_controller(shapes[j], masses(static_cast<Index>(j)), 1.0 / fb.ts);
  return fb;
}

namespace {

// The observer's model without its disturbance states, sampled (ZOH) at the loop's rate:
// u → y and u → z, the first disturbance d → y and d → z when the model has it (has_d), with
// the frequencies of its lightly damped modes.
struct SampledModel {
  StateSpace uy, uz, dy, dz;
  bool has_d = false;
  Vector modes_hz, damping;
};

SampledModel sampled_model(const ObserverDesign& obs, double ts) {
  POISE_THROW_UNLESS(obs.ok(), "observer: the design failed (" + obs.message + ")");
  const AugmentedPlant& p = obs.plant;
  const Index nx = p.nx;
  POISE_THROW_UNLESS(
      nx > 0 && p.A.rows() >= nx && p.Bu.rows() == p.A.rows() && p.Cy.cols() == p.A.rows(),
      "observer: expected its continuous augmented plant (A, Bu, Cy)");
  POISE_THROW_UNLESS(p.Cz.rows() >= 1 && p.Cz.cols() == p.A.rows(),
                     "observer: its model has no POI output z, which the design's "
                     "specification is stated on");
  const Matrix A = p.A.topLeftCorner(nx, nx), B = p.Bu.topRows(nx);
  const Matrix Dy = p.Dyu.size() ? p.Dyu : Matrix::Zero(p.Cy.rows(), B.cols());
  const Matrix Dz = p.Dzu.size() ? Matrix(p.Dzu.topRows(1)) : Matrix::Zero(1, B.cols());
  SampledModel m;
  m.uy = c2d(StateSpace(A, B, p.Cy.leftCols(nx), Dy), ts);
  m.uz = c2d(StateSpace(A, B, p.Cz.topRows(1).leftCols(nx), Dz), ts);
  // The plant's own d input: the augmented blocks are B̃d C_a, D̃yd C_a and D̃zd C_a (eq. (12)),
  // so with C_a of full row rank B̃d = (B̃d C_a) C_a⁺, C_a⁺ = C_aᵀ (C_a C_aᵀ)⁻¹.
  const Index na = p.na;
  if (na > 0 && p.Cd.rows() >= 1 && p.A.cols() == nx + na) {
    const Matrix Ca = p.Cd.rightCols(na);
    const Eigen::JacobiSVD<Matrix> sv(Ca);
    const Vector s = sv.singularValues();
    if (s.size() == Ca.rows() && s(s.size() - 1) > 1e-12 * s(0)) {
      const Matrix pinv = Ca.transpose() * (Ca * Ca.transpose()).inverse();
      const Matrix Bd = (p.A.block(0, nx, nx, na) * pinv).leftCols(1);
      const Matrix Dyd = (p.Cy.rightCols(na) * pinv).leftCols(1);
      const Matrix Dzd = (p.Cz.topRows(1).rightCols(na) * pinv).leftCols(1);
      m.dy = c2d(StateSpace(A, Bd, p.Cy.leftCols(nx), Dyd), ts);
      m.dz = c2d(StateSpace(A, Bd, p.Cz.topRows(1).leftCols(nx), Dzd), ts);
      m.has_d = true;
    }
  }
  // Its flexible modes (for the margin grid): complex poles, ω = |λ|, ζ = −Re λ/|λ|.
  const CVector ev = A.eigenvalues();
  std::vector<double> f, z;
  for (Index i = 0; i < ev.size(); ++i) {
    const double w = std::abs(ev(i));
    if (ev(i).imag() > 0 && w > 1e-3) {
      f.push_back(w / (2 * M_PI));
      z.push_back(-ev(i).real() / w);
    }
  }
  m.modes_hz = Eigen::Map<const Vector>(f.data(), static_cast<Index>(f.size()));
  m.damping = Eigen::Map<const Vector>(z.data(), static_cast<Index>(z.size()));
  return m;
}

// The closed loop of a plant with feedthrough D_p and a controller with D_K (u = K y): with
// E = (I − D_p D_K)⁻¹, y = E (C_p x_p + D_p C_K x_K), u = C_K x_K + D_K y.
void model_loop_poles(const StateSpace& P, const StateSpace& K, LoopStability& s) {
  const Index np = P.num_states(), nk = K.num_states(), ny = P.num_outputs();
  const Matrix E = (Matrix::Identity(ny, ny) - P.D() * K.D()).inverse();
  const Matrix Cy_p = E * P.C(), Cy_k = E * P.D() * K.C();
  const Matrix Cu_p = K.D() * Cy_p, Cu_k = K.C() + K.D() * Cy_k;
  Matrix A(np + nk, np + nk);
  A << P.A() + P.B() * Cu_p, P.B() * Cu_k, K.B() * Cy_p, K.A() + K.B() * Cy_k;
  const CVector ev = A.eigenvalues();
  s.unstable_poles = 0;
  s.max_abs_pole = 0.0;
  for (Index i = 0; i < ev.size(); ++i) {
    const double r = std::abs(ev(i));
    if (r >= 1.0) ++s.unstable_poles;
    if (r > s.max_abs_pole) {
      s.max_abs_pole = r;
      s.max_abs_pole_hz = std::abs(std::arg(ev(i))) / (2 * M_PI * K.ts());
    }
  }
  s.stable = s.max_abs_pole < 1.0;
  s.message = s.stable ? ""
                       : "unstable on the model: " + std::to_string(s.unstable_poles) +
                             " closed-loop pole(s) outside the unit circle";
}

// What every evaluation shares: the sampled model, its responses on the grid and at f_t, f_h,
// the hood's rigid-body force at the plant input and the conventional loop's z there.
struct DesignContext {
  SampledModel model;
  bool use_d = false;  // the model's d input, else the rigid-body force w
  Vector grid, f2;     // the margin grid; [f_low, f_t, f_h]
  std::vector<CMatrix> p_grid, py2, pz2, pyd2, pzd2;
  Vector w;                       // A g_dᵀ
  std::array<Complex, 3> z_conv;  // the conventional loop's z at f_low, f_t, f_h
};

// The POI's response at the three frequencies: to the model's d, z = P_zd + P_zu K (I − P_yu K)⁻¹
// P_yd; to the rigid-body force, z = P_zu (I − K P_yu)⁻¹ w.
std::array<Complex, 3> poi_response(const DesignContext& c, const StateSpace& kyu) {
  const FrfData gk = frequency_response(kyu, c.f2);
  std::array<Complex, 3> z{};
  for (size_t k = 0; k < 3; ++k) {
    const CMatrix& K = gk.at(static_cast<Index>(k));
    const CMatrix& P = c.py2[k];
    if (c.use_d) {
      const CMatrix I = CMatrix::Identity(P.rows(), P.rows());
      const CMatrix y = (I - P * K).partialPivLu().solve(c.pyd2[k]);
      z[k] = (c.pzd2[k] + c.pz2[k] * K * y)(0, 0);
    } else {
      const CMatrix I = CMatrix::Identity(K.rows(), K.rows());
      const CVector up = (I - K * P).partialPivLu().solve(c.w.cast<Complex>());
      z[k] = (c.pz2[k] * up)(0);
    }
  }
  return z;
}

DesignContext design_context(const DofFeedback& baseline, const ObserverDesign& obs,
                             const InferentialDesignSpec& spec) {
  DesignContext c;
  c.model = sampled_model(obs, baseline.ts);
  c.grid = margin_grid(baseline.ts, c.model.modes_hz, c.model.damping, spec.margin_points);
  c.f2 = Vector(3);
  // Increasing, as frequency_response asks; without low_hz its entry is only computed.
  c.f2 << (spec.low_hz > 0 ? spec.low_hz : 0.1 * spec.target_hz), spec.target_hz, spec.above_hz;
  POISE_THROW_UNLESS(spec.above_hz < 0.5 / baseline.ts,
                     "design.above_hz: expected below the Nyquist frequency " +
                         format_number(0.5 / baseline.ts) + " Hz");
  c.p_grid = frequency_response(c.model.uy, c.grid).response();
  c.py2 = frequency_response(c.model.uy, c.f2).response();
  c.pz2 = frequency_response(c.model.uz, c.f2).response();
  c.use_d = c.model.has_d && spec.force == DesignForce::kModelDisturbance;
  if (c.use_d) {
    c.pyd2 = frequency_response(c.model.dy, c.f2).response();
    c.pzd2 = frequency_response(c.model.dz, c.f2).response();
  }
  c.w = baseline.A * baseline.disturbance_row;
  const StateSpace k0 = inferential_controller(baseline, nullptr).select("y", "u");
  c.z_conv = poi_response(c, k0);
  return c;
}

DesignFigures figures_in(const DesignContext& c, const DofFeedback& fb, const ObserverDesign* obs,
                         const InferentialOptions& opt) {
  const StateSpace kyu = inferential_controller(fb, obs, opt).select("y", "u");
  DesignFigures d;
  model_loop_poles(c.model.uy, kyu, d.stability);
  loop_margins(c.p_grid, frequency_response(kyu, c.grid).response(), c.grid, d.stability);
  const std::array<Complex, 3> z = poi_response(c, kyu);
  d.low_ratio = std::abs(z[0]) / std::abs(c.z_conv[0]);
  d.target_ratio = std::abs(z[1]) / std::abs(c.z_conv[1]);
  d.above_ratio = std::abs(z[2]) / std::abs(c.z_conv[2]);
  return d;
}

double margin_of(const DesignFigures& d) {
  return std::min(d.stability.modulus_margin, d.stability.modulus_margin_output);
}

// J(p) of the file comment.
double penalized_cost(const DesignFigures& d, const InferentialDesignSpec& spec) {
  const double low = spec.low_hz > 0 ? std::max(0.0, d.low_ratio - 1.0) : 0.0;
  return d.above_ratio + 20.0 * std::max(0.0, d.target_ratio - spec.target_ratio) + 20.0 * low +
         20.0 * std::max(0.0, spec.modulus_margin - margin_of(d)) +
         (d.stability.stable ? 0.0 : 10.0);
}

// What the best point misses, or "" when it meets the specification.
std::string missed(const DesignFigures& d, const InferentialDesignSpec& spec) {
  std::string m;
  const auto add = [&](const std::string& s) { m += (m.empty() ? "" : "; ") + s; };
  if (!d.stability.stable) add(d.stability.message);
  if (d.target_ratio > spec.target_ratio)
    add("ratio at " + format_number(spec.target_hz) + " Hz " + format_number(d.target_ratio, 3) +
        " above " + format_number(spec.target_ratio));
  if (spec.low_hz > 0 && d.low_ratio > 1.0)
    add("ratio at " + format_number(spec.low_hz) + " Hz " + format_number(d.low_ratio, 3) +
        " above 1 (the conventional loop rejects better there)");
  if (margin_of(d) < spec.modulus_margin)
    add("modulus margin " + format_number(margin_of(d), 3) + " below " +
        format_number(spec.modulus_margin));
  return m;
}

// The shapes of parameters p = ln(f_c, integrator, lead, low-pass ratios), clamped to bounds.
struct ShapeSpace {
  std::array<DofControllerShape, 3> base;
  double fs = 0.0, fc0 = 0.0;
  std::array<double, 4> lo{}, hi{};
  ShapeSpace(const std::array<DofControllerShape, 3>& b, double fs_hz) : base(b), fs(fs_hz) {
    fc0 = b[0].bandwidth_hz;
    lo = {std::log(0.5 * fc0), std::log(0.005), std::log(1.5), std::log(2.0)};
    hi = {std::log(3.0 * fc0), std::log(0.5), std::log(100.0), std::log(50.0)};
  }
  std::array<double, 4> clamp(std::array<double, 4> p) const {
    for (size_t i = 0; i < 4; ++i) p[i] = std::clamp(p[i], lo[i], hi[i]);
    // The low-pass stays below 0.45 fs.
    p[3] = std::min(p[3], std::log(0.45 * fs) - p[0]);
    return p;
  }
  std::array<DofControllerShape, 3> shapes(const std::array<double, 4>& p) const {
    std::array<DofControllerShape, 3> s = base;
    for (DofControllerShape& x : s) {
      x.bandwidth_hz = std::exp(p[0]);
      x.integrator_ratio = std::exp(p[1]);
      x.lead_ratio = std::exp(p[2]);
      x.lowpass_ratio = std::exp(p[3]);
    }
    return s;
  }
};

// Nelder–Mead on f from x0 (standard coefficients 1, 2, ½, ½; Lagarias et al. 1998), at most
// @p budget evaluations; returns the best vertex.
template <class F>
std::array<double, 4> nelder_mead(const F& f, const std::array<double, 4>& x0, double step,
                                  Index budget, Index& used) {
  using P = std::array<double, 4>;
  std::array<P, 5> x;
  std::array<double, 5> fx{};
  x[0] = x0;
  fx[0] = f(x0);
  ++used;
  for (size_t i = 0; i < 4; ++i) {
    x[i + 1] = x0;
    x[i + 1][i] += step;
    fx[i + 1] = f(x[i + 1]);
    ++used;
  }
  const auto comb = [](const P& a, const P& b, double t) {  // a + t (b − a)
    P r;
    for (size_t i = 0; i < 4; ++i) r[i] = a[i] + t * (b[i] - a[i]);
    return r;
  };
  while (used + 2 <= budget) {
    std::array<size_t, 5> o{0, 1, 2, 3, 4};
    std::sort(o.begin(), o.end(), [&](size_t a, size_t b) { return fx[a] < fx[b]; });
    if (fx[o[4]] - fx[o[0]] < 1e-5) break;
    P c{};
    for (size_t k = 0; k < 4; ++k)
      for (size_t i = 0; i < 4; ++i) c[i] += x[o[k]][i] / 4.0;
    const size_t w = o[4];
    const P xr = comb(c, x[w], -1.0);
    const double fr = f(xr);
    ++used;
    if (fr < fx[o[0]]) {
      const P xe = comb(c, x[w], -2.0);
      const double fe = f(xe);
      ++used;
      if (fe < fr)
        x[w] = xe, fx[w] = fe;
      else
        x[w] = xr, fx[w] = fr;
    } else if (fr < fx[o[3]]) {
      x[w] = xr, fx[w] = fr;
    } else {
      const bool outside = fr < fx[w];
      const P xc = comb(c, outside ? xr : x[w], 0.5);
      const double fcn = f(xc);
      ++used;
      if (fcn < (outside ? fr : fx[w])) {
        x[w] = xc, fx[w] = fcn;
      } else {
        // Shrink toward the best vertex.
        for (size_t k = 1; k < 5 && used < budget; ++k) {
          x[o[k]] = comb(x[o[0]], x[o[k]], 0.5);
          fx[o[k]] = f(x[o[k]]);
          ++used;
        }
      }
    }
  }
  size_t best = 0;
  for (size_t k = 1; k < 5; ++k)
    if (fx[k] < fx[best]) best = k;
  return x[best];
}

}  // namespace

DesignFigures design_figures(const DofFeedback& fb, const DofFeedback& baseline,
                             const ObserverDesign* observer, const InferentialOptions& options,
                             const ObserverDesign& model, const InferentialDesignSpec& spec) {
  spec.validate();
  fb.validate();
  const DesignContext c = design_context(baseline, model, spec);
  return figures_in(c, fb, observer, options);
}

InferentialDesign design_inferential_loop(const DofFeedback& baseline,
                                          const std::array<DofControllerShape, 3>& base_shapes,
                                          const ObserverDesign& obs, const InferentialOptions& loop,
                                          const InferentialDesignSpec& spec) {
  spec.validate();
  loop.validate();
  baseline.validate();
  for (const DofControllerShape& s : base_shapes) s.validate(1.0 / baseline.ts);
  const DesignContext c = design_context(baseline, obs, spec);
  // The masses of the controlled coordinates from the model: diag (S M_inv A)⁻¹.
  const Vector masses = [&] {
    const AugmentedPlant& p = obs.plant;
    const Matrix Dyu = p.Dyu.size() ? p.Dyu : Matrix::Zero(p.Cy.rows(), p.Bu.cols());
    return Vector(
        controlled_mass_matrix(baseline, rigid_body_mass_inverse(StateSpace(p.A, p.Bu, p.Cy, Dyu)))
            .diagonal());
  }();
  const ShapeSpace space(base_shapes, 1.0 / baseline.ts);
  InferentialDesign d;
  d.spec = spec;
  d.baseline = figures_in(c, baseline, &obs, loop);
  const auto evaluate = [&](const std::array<double, 4>& p) {
    return figures_in(c, shaped_feedback(baseline, space.shapes(space.clamp(p)), masses), &obs,
                      loop);
  };
  const auto cost = [&](const std::array<double, 4>& p) {
    return penalized_cost(evaluate(p), spec);
  };
  // The coarse grid.
  std::array<double, 4> best{};
  double best_cost = std::numeric_limits<double>::infinity();
  for (double fc : {1.0, 1.15, 1.3, 1.45})
    for (double ir : {0.02, 0.05, 0.1})
      for (double lead : {4.0, 6.0, 9.0, 16.0})
        for (double lp : {5.0, 10.0, 20.0}) {
          if (d.evaluations >= spec.max_evaluations) break;
          const std::array<double, 4> p =
              space.clamp({std::log(fc * space.fc0), std::log(ir), std::log(lead), std::log(lp)});
          const double j = cost(p);
          ++d.evaluations;
          if (j < best_cost) best_cost = j, best = p;
        }
  // Nelder–Mead from the best grid point, steps of about 15 % in each parameter.
  if (d.evaluations + 5 <= spec.max_evaluations)
    best =
        space.clamp(nelder_mead(cost, best, std::log(1.15), spec.max_evaluations, d.evaluations));
  d.shapes = space.shapes(space.clamp(best));
  d.feedback = shaped_feedback(baseline, d.shapes, masses);
  d.model = figures_in(c, d.feedback, &obs, loop);
  d.message = missed(d.model, spec);
  d.status = d.message.empty() ? DesignStatus::kMet : DesignStatus::kNotMet;
  return d;
}

CompensationDesign design_compensation(const DofFeedback& fb, const DofFeedback& baseline,
                                       const ObserverDesign& obs, const InferentialOptions& loop,
                                       const InferentialDesignSpec& spec) {
  spec.validate();
  loop.validate();
  fb.validate();
  const DesignContext c = design_context(baseline, obs, spec);
  CompensationDesign best;
  best.options = loop;
  best.options.compensate_disturbance = false;
  best.model = figures_in(c, fb, &obs, best.options);
  const auto keeps = [&](const DesignFigures& f) {
    return f.stability.stable && margin_of(f) >= spec.compensation_margin;
  };
  bool found = false;
  for (double hz : spec.compensation_hz) {
    InferentialOptions o = loop;
    o.compensate_disturbance = true;
    o.compensation_hz = hz;
    // The largest α that keeps the margin: bisection on [0, 1] (12 steps, α to 2.4·10⁻⁴).
    double lo = 0.0, hi = 1.0;
    o.compensation_gain = 1.0;
    DesignFigures at_lo;
    DesignFigures f = figures_in(c, fb, &obs, o);
    if (keeps(f)) {
      lo = 1.0;
      at_lo = f;
    } else {
      for (int k = 0; k < 12; ++k) {
        o.compensation_gain = 0.5 * (lo + hi);
        f = figures_in(c, fb, &obs, o);
        if (keeps(f)) {
          lo = o.compensation_gain;
          at_lo = f;
        } else {
          hi = o.compensation_gain;
        }
      }
    }
    if (lo <= 0.0) continue;
    o.compensation_gain = lo;
    if (!found || at_lo.target_ratio < best.model.target_ratio) {
      best.options = o;
      best.model = at_lo;
      found = true;
    }
  }
  best.status = found ? DesignStatus::kMet : DesignStatus::kNotMet;
  if (!found)
    best.message = "no d̂ compensation keeps the modulus margin " +
                   format_number(spec.compensation_margin) + " on both sides on the model";
  return best;
}

}  // namespace poise
