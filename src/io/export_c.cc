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
