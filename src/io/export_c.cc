#include "poise/io/export_c.h"

#include <cctype>
#include <limits>
#include <sstream>

#include "poise/core/error.h"
#include "poise/core/format.h"
#include "poise/io/atomic_file.h"

namespace poise {
namespace {

// A double literal with 17 significant digits (every double reads back exactly). C needs a
// decimal point or an exponent for a double literal only for style; whole numbers get ".0".
std::string num(double v) {
  std::string s = format_number(v, std::numeric_limits<double>::max_digits10);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

// A row-major static array; C has no zero-length arrays, so an empty matrix gets one zero.
void emit_array(std::ostringstream& os, const std::string& name, const Matrix& m,
                const std::string& doc) {
  os << "/* " << doc << ": " << m.rows() << " x " << m.cols() << ", row-major. */\n";
  os << "static const double " << name << "[" << std::max<Index>(m.size(), 1) << "] = {";
  if (m.size() == 0) os << "0.0";
  for (Index i = 0; i < m.rows(); ++i) {
    os << "\n   ";
    for (Index j = 0; j < m.cols(); ++j) os << " " << num(m(i, j)) << ",";
  }
  os << "\n};\n\n";
}

// Refuses a prefix that is not a C identifier; returns it upper-cased for the macros.
std::string macro_prefix(const std::string& prefix) {
  bool ident = !prefix.empty() && !std::isdigit(static_cast<unsigned char>(prefix[0]));
  for (char c : prefix) ident = ident && (std::isalnum(static_cast<unsigned char>(c)) || c == '_');
  POISE_THROW_UNLESS(ident, "prefix: expected a C identifier, got \"" + prefix + "\"");
  std::string P = prefix;
  for (char& c : P) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return P;
}

}  // namespace

std::string observer_c_header(const ObserverDesign& d, const std::string& prefix) {
  POISE_THROW_UNLESS(d.ok(), "design: the observer design failed: " + d.message);
  POISE_THROW_UNLESS(d.ts > 0 && d.M.size() > 0,
                     "design: the C export needs a discrete design (ts > 0)");
  const std::string P = macro_prefix(prefix);

  const Index n = d.num_states(), nu = d.nu(), ny = d.ny(), nz = d.nz(), nd = d.nd();
  const Matrix IMC = Matrix::Identity(n, n) - d.M * d.plant.Cy;
  Matrix W(n, n + nu + ny);
  W << IMC * d.Ad, IMC * d.Bud - d.M * d.plant.Dyu, d.M;
  Matrix Cout(nz + nd, n);
  Cout << d.plant.Cz, d.plant.Cd;

  std::ostringstream os;
  os << "/* " << prefix
     << ".h: discrete POI observer (current estimator) written by poise export --c.\n"
     << " * Dependency-free C; include it in one translation unit (all symbols are static).\n"
     << " *\n"
     << " *   x(k) = W [x(k-1); u(k-1); y(k)],   W = [(I - M Cy) Ad, (I - M Cy) Bd - M Dyu, M]\n"
     << " *   z_hat(k) = Cz x(k) + Dzu u(k-1),    d_hat(k) = Cd x(k)\n"
     << " *\n"
     << " * Call " << prefix << "_step once per sample with the input held over the last interval\n"
     << " * (u_prev) and the sensors now (y); start with state[] all zeros. SI units.\n"
     << " * States: " << n << " (plant " << d.plant.nx << ", disturbance model " << d.plant.na
     << ", " << d.disturbance.kind << "); r = " << num(d.tuning.r) << ". */\n"
     << "#ifndef " << P << "_H\n#define " << P << "_H\n\n"
     << "#define " << P << "_N " << n << "\n#define " << P << "_NU " << nu << "\n#define " << P
     << "_NY " << ny << "\n#define " << P << "_NZ " << nz << "\n#define " << P << "_ND " << nd
     << "\n#define " << P << "_TS " << num(d.ts) << "\n\n";
  emit_array(os, prefix + "_W", W, "W = [Phi Gamma M]");
  emit_array(os, prefix + "_Cout", Cout, "[Cz; Cd]");
  emit_array(os, prefix + "_Dzu", d.plant.Dzu, "Dzu");
  const Index nv = n + nu + ny;
  os << "/* One sample: state (" << n << ") is updated in place; z_hat (" << nz << ") and d_hat ("
     << nd << ") are written. */\n"
     << "static void " << prefix
     << "_step(double state[], const double u_prev[], const double y[],\n"
     << "                                 double z_hat[], double d_hat[]) {\n"
     << "  double v[" << nv << "];\n"
     << "  int i, j;\n"
     << "  for (i = 0; i < " << n << "; ++i) v[i] = state[i];\n"
     << "  for (i = 0; i < " << nu << "; ++i) v[" << n << " + i] = u_prev[i];\n"
     << "  for (i = 0; i < " << ny << "; ++i) v[" << n + nu << " + i] = y[i];\n"
     << "  for (i = 0; i < " << n << "; ++i) {\n"
     << "    double s = 0.0;\n"
     << "    for (j = 0; j < " << nv << "; ++j) s += " << prefix << "_W[i * " << nv
     << " + j] * v[j];\n"
     << "    state[i] = s;\n"
     << "  }\n"
     << "  for (i = 0; i < " << nz + nd << "; ++i) {\n"
     << "    double s = 0.0;\n"
     << "    for (j = 0; j < " << n << "; ++j) s += " << prefix << "_Cout[i * " << n
     << " + j] * state[j];\n"
     << "    if (i < " << nz << ") {\n"
     << "      for (j = 0; j < " << nu << "; ++j) s += " << prefix << "_Dzu[i * " << nu
     << " + j] * u_prev[j];\n"
     << "      z_hat[i] = s;\n"
     << "    } else {\n"
     << "      d_hat[i - " << nz << "] = s;\n"
     << "    }\n"
     << "  }\n"
     << "  (void)d_hat;\n"
     << "}\n\n#endif /* " << P << "_H */\n";
  return os.str();
}

void write_observer_c_header(const ObserverDesign& design, const std::filesystem::path& path,
                             const std::string& prefix) {
  write_file_atomic(path, observer_c_header(design, prefix));
}

std::string scheduled_observer_c_header(const ScheduledObserverDesign& s,
                                        const std::string& prefix) {
  POISE_THROW_UNLESS(s.nx() >= 1 && s.ny_grid() >= 1 &&
                         static_cast<Index>(s.designs.size()) == s.nx() * s.ny_grid(),
                     "scheduled observer: expected one design per grid point");
  const std::string P = macro_prefix(prefix);
  const ObserverDesign& d0 = s.designs.front();
  const Index n = d0.num_states(), nu = d0.nu(), ny = d0.ny(), nz = d0.nz(), nd = d0.nd();
  const Index G = static_cast<Index>(s.designs.size()), nv = n + nu + ny;
  // The grid as the runtime sees it (ScheduledObserverRuntime: first point and mean spacing).
  const auto spacing = [](const Vector& g) {
    return g.size() > 1 ? (g(g.size() - 1) - g(0)) / static_cast<double>(g.size() - 1) : 0.0;
  };
  const double hx = spacing(s.grid_x), hy = spacing(s.grid_y);
  POISE_THROW_UNLESS((s.nx() == 1 || hx > 0.0) && (s.ny_grid() == 1 || hy > 0.0) &&
                         s.grid_x.allFinite() && s.grid_y.allFinite(),
                     "scheduled observer: expected a finite, increasing grid");
  Matrix W(G * n, nv), Cout(G * (nz + nd), n), Dzu(G * nz, nu);
  for (Index g = 0; g < G; ++g) {
    const ObserverDesign& d = s.designs[static_cast<size_t>(g)];
    POISE_THROW_UNLESS(
        d.ok() && d.ts > 0 && d.M.size() > 0,
        "scheduled observer: design " + std::to_string(g) + " is not a successful discrete design");
    POISE_THROW_UNLESS(d.num_states() == n && d.nu() == nu && d.ny() == ny && d.nz() == nz &&
                           d.nd() == nd && d.ts == d0.ts,
                       "scheduled observer: design " + std::to_string(g) +
                           " differs in its sizes or Ts from the first");
    const Matrix IMC = Matrix::Identity(n, n) - d.M * d.plant.Cy;
    W.middleRows(g * n, n) << IMC * d.Ad, IMC * d.Bud - d.M * d.plant.Dyu, d.M;
    Cout.middleRows(g * (nz + nd), nz + nd) << d.plant.Cz, d.plant.Cd;
    Dzu.middleRows(g * nz, nz) = d.plant.Dzu;
  }
  const std::string T = prefix + "_state";
  std::ostringstream os;
  os << "/* " << prefix << ".h: position-scheduled POI observer written by poise export --c.\n"
     << " * Dependency-free C89; include it in one translation unit (all symbols are static).\n"
     << " *\n"
     << " * " << G << " designs of the discrete current estimator on a " << s.nx() << " x "
     << s.ny_grid() << " grid of positions (x, y) of the POI and the hood, x fastest:\n"
     << " * design g = i + " << s.nx() << " j sits at (" << P << "_X0 + i " << P << "_HX, " << P
     << "_Y0 + j " << P << "_HY). For each design\n"
     << " *   x(k) = W_g [x(k-1); u(k-1); y(k)],  z_hat(k) = Cz_g x(k) + Dzu_g u(k-1),  "
        "d_hat(k) = Cd_g x(k).\n"
     << " * Hand-over: the design nearest to the position runs; when the position has moved\n"
     << " * more than half a spacing along an axis from the design in use, x is handed\n"
     << " * unchanged to the nearest design (all designs share their state coordinates).\n"
     << " * Outside the grid the nearest edge design runs. No allocation, no libm.\n"
     << " * Use: " << T << " s; " << prefix << "_reset(&s, px, py); then once per sample\n"
     << " * " << prefix << "_step(&s, u_prev, y, px, py, z_hat, d_hat). SI units.\n"
     << " * States: " << n << " (plant " << d0.plant.nx << ", disturbance model " << d0.plant.na
     << ", " << d0.disturbance.kind << "); r = " << num(d0.tuning.r) << ". */\n"
     << "#ifndef " << P << "_H\n#define " << P << "_H\n\n"
     << "#define " << P << "_N " << n << "\n#define " << P << "_NU " << nu << "\n#define " << P
     << "_NY " << ny << "\n#define " << P << "_NZ " << nz << "\n#define " << P << "_ND " << nd
     << "\n#define " << P << "_TS " << num(d0.ts) << "\n#define " << P << "_GRID_NX " << s.nx()
     << "\n#define " << P << "_GRID_NY " << s.ny_grid() << "\n#define " << P << "_DESIGNS " << G
     << "\n#define " << P << "_X0 " << num(s.grid_x(0)) << "\n#define " << P << "_Y0 "
     << num(s.grid_y(0)) << "\n#define " << P << "_HX " << num(hx) << "\n#define " << P << "_HY "
     << num(hy) << "\n\n";
  emit_array(os, prefix + "_W", W, "W_g = [Phi Gamma M] of every design, stacked");
  emit_array(os, prefix + "_Cout", Cout, "[Cz; Cd] of every design, stacked");
  emit_array(os, prefix + "_Dzu", Dzu, "Dzu of every design, stacked");
  os << "/* The observer's state: x (x_hat(k-1)), the design in use, the hand-overs. */\n"
     << "typedef struct {\n  double x[" << n << "];\n  int design;\n  long switches;\n} " << T
     << ";\n\n"
     << "/* The grid index nearest to v along one axis: round((v - v0) / h), clamped. */\n"
     << "static int " << prefix << "_axis(double v, double v0, double h, int n) {\n"
     << "  double t;\n  int i;\n"
     << "  if (n == 1 || !(h > 0.0)) return 0;\n"
     << "  t = (v - v0) / h;\n"
     << "  if (!(t >= 0.0)) return 0; /* also a position that is not a number */\n"
     << "  if (t >= (double)(n - 1)) return n - 1;\n"
     << "  i = (int)t;\n"
     << "  if (t - (double)i >= 0.5) ++i; /* halves away from zero, as round() */\n"
     << "  return i > n - 1 ? n - 1 : i;\n}\n\n"
     << "/* The design nearest to the position (px, py), m. */\n"
     << "static int " << prefix << "_nearest(double px, double py) {\n"
     << "  return " << prefix << "_axis(px, " << P << "_X0, " << P << "_HX, " << P
     << "_GRID_NX) +\n         " << P << "_GRID_NX * " << prefix << "_axis(py, " << P << "_Y0, "
     << P << "_HY, " << P << "_GRID_NY);\n}\n\n"
     << "/* x = 0, the design nearest to (px, py) in use, no hand-overs yet. */\n"
     << "static void " << prefix << "_reset(" << T << "* s, double px, double py) {\n"
     << "  int i;\n"
     << "  for (i = 0; i < " << n << "; ++i) s->x[i] = 0.0;\n"
     << "  s->design = " << prefix << "_nearest(px, py);\n"
     << "  s->switches = 0;\n}\n\n"
     << "/* One sample at the position (px, py) now: the hand-over, then the step of the design\n"
     << " * in use; z_hat (" << nz << ") and d_hat (" << nd << ") are written. */\n"
     << "static void " << prefix << "_step(" << T
     << "* s, const double u_prev[], const double y[], double px,\n"
     << "                              double py, double z_hat[], double d_hat[]) {\n"
     << "  double v[" << nv << "];\n"
     << "  const double* W;\n  const double* C;\n  const double* D;\n"
     << "  int i, j, g = " << prefix << "_nearest(px, py);\n"
     << "  if (g != s->design) {\n    s->design = g;\n    ++s->switches;\n  }\n"
     << "  W = " << prefix << "_W + (long)g * " << n * nv << ";\n"
     << "  C = " << prefix << "_Cout + (long)g * " << (nz + nd) * n << ";\n"
     << "  D = " << prefix << "_Dzu + (long)g * " << nz * nu << ";\n"
     << "  for (i = 0; i < " << n << "; ++i) v[i] = s->x[i];\n"
     << "  for (i = 0; i < " << nu << "; ++i) v[" << n << " + i] = u_prev[i];\n"
     << "  for (i = 0; i < " << ny << "; ++i) v[" << n + nu << " + i] = y[i];\n"
     << "  for (i = 0; i < " << n << "; ++i) {\n"
     << "    double a = 0.0;\n"
     << "    for (j = 0; j < " << nv << "; ++j) a += W[i * " << nv << " + j] * v[j];\n"
     << "    s->x[i] = a;\n"
     << "  }\n"
     << "  for (i = 0; i < " << nz + nd << "; ++i) {\n"
     << "    double a = 0.0;\n"
     << "    for (j = 0; j < " << n << "; ++j) a += C[i * " << n << " + j] * s->x[j];\n"
     << "    if (i < " << nz << ") {\n"
     << "      for (j = 0; j < " << nu << "; ++j) a += D[i * " << nu << " + j] * u_prev[j];\n"
     << "      z_hat[i] = a;\n"
     << "    } else {\n"
     << "      d_hat[i - " << nz << "] = a;\n"
     << "    }\n"
     << "  }\n"
     << "  (void)d_hat;\n"
     << "}\n\n#endif /* " << P << "_H */\n";
  return os.str();
}

void write_scheduled_observer_c_header(const ScheduledObserverDesign& design,
                                       const std::filesystem::path& path,
                                       const std::string& prefix) {
  write_file_atomic(path, scheduled_observer_c_header(design, prefix));
}

std::string controller_c_header(const StateSpace& k, const std::string& prefix) {
  POISE_THROW_UNLESS(k.is_discrete(), "controller: the C export needs a discrete system (ts > 0)");
  const std::string P = macro_prefix(prefix);
  const Index n = k.num_states(), ni = k.num_inputs(), no = k.num_outputs();
  const auto names = [](const std::vector<Channel>& ch) {
    std::string s;
    for (size_t i = 0; i < ch.size(); ++i) s += (i ? ", " : "") + ch[i].name;
    return s;
  };
  std::ostringstream os;
  os << "/* " << prefix << ".h: discrete controller written by poise export.\n"
     << " * Dependency-free C; include it in one translation unit (all symbols are static).\n"
     << " *\n"
     << " *   out(k) = C x(k) + D in(k),   x(k+1) = A x(k) + B in(k)\n"
     << " *\n"
     << " * in  = [" << names(k.inputs()) << "]\n"
     << " * out = [" << names(k.outputs()) << "]\n"
     << " * Call " << prefix
     << "_step once per sample with the inputs now; start with state[] all\n"
     << " * zeros. SI units. */\n"
     << "#ifndef " << P << "_H\n#define " << P << "_H\n\n"
     << "#define " << P << "_N " << n << "\n#define " << P << "_NIN " << ni << "\n#define " << P
     << "_NOUT " << no << "\n#define " << P << "_TS " << num(k.ts()) << "\n\n";
  emit_array(os, prefix + "_A", k.A(), "A");
  emit_array(os, prefix + "_B", k.B(), "B");
  emit_array(os, prefix + "_C", k.C(), "C");
  emit_array(os, prefix + "_D", k.D(), "D");
  os << "/* One sample: out (" << no << ") is written, state (" << n << ") updated in place. */\n"
     << "static void " << prefix << "_step(double state[], const double in[], double out[]) {\n"
     << "  double x[" << std::max<Index>(n, 1) << "];\n"
     << "  int i, j;\n"
     << "  for (i = 0; i < " << no << "; ++i) {\n"
     << "    double s = 0.0;\n"
     << "    for (j = 0; j < " << n << "; ++j) s += " << prefix << "_C[i * " << n
     << " + j] * state[j];\n"
     << "    for (j = 0; j < " << ni << "; ++j) s += " << prefix << "_D[i * " << ni
     << " + j] * in[j];\n"
     << "    out[i] = s;\n"
     << "  }\n"
     << "  for (i = 0; i < " << n << "; ++i) {\n"
     << "    double s = 0.0;\n"
     << "    for (j = 0; j < " << n << "; ++j) s += " << prefix << "_A[i * " << n
     << " + j] * state[j];\n"
     << "    for (j = 0; j < " << ni << "; ++j) s += " << prefix << "_B[i * " << ni
     << " + j] * in[j];\n"
     << "    x[i] = s;\n"
     << "  }\n"
     << "  for (i = 0; i < " << n << "; ++i) state[i] = x[i];\n"
     << "}\n\n#endif /* " << P << "_H */\n";
  return os.str();
}

void write_controller_c_header(const StateSpace& controller, const std::filesystem::path& path,
                               const std::string& prefix) {
  write_file_atomic(path, controller_c_header(controller, prefix));
}

}  // namespace poise
