#include "poise/core/error.h"

#include <sstream>

namespace poise {

std::string shape_string(Index rows, Index cols) {
  std::ostringstream os;
  os << rows << "×" << cols;
  return os.str();
}

void require_shape(const std::string& name, const Matrix& m, Index rows, Index cols) {
  const bool rows_ok = rows < 0 || m.rows() == rows;
  const bool cols_ok = cols < 0 || m.cols() == cols;
  if (rows_ok && cols_ok) return;
  const std::string r = rows < 0 ? std::string("any") : std::to_string(rows);
  const std::string c = cols < 0 ? std::string("any") : std::to_string(cols);
  throw InvalidArgument(name + ": expected " + r + "×" + c + ", got " +
                        shape_string(m.rows(), m.cols()));
}

Index require_square(const std::string& name, const Matrix& m) {
  if (m.rows() != m.cols()) {
    throw InvalidArgument(name + ": expected a square matrix, got " +
                          shape_string(m.rows(), m.cols()));
  }
  return m.rows();
}

void require_finite(const std::string& name, const Matrix& m) {
  if (!m.allFinite()) {
    for (Index j = 0; j < m.cols(); ++j)
      for (Index i = 0; i < m.rows(); ++i)
        if (!std::isfinite(m(i, j)))
          throw InvalidArgument(name + ": expected finite entries, got " + std::to_string(m(i, j)) +
                                " at (" + std::to_string(i) + ", " + std::to_string(j) + ")");
  }
}

void require_finite(const std::string& name, const CMatrix& m) {
  if (!m.allFinite()) {
    for (Index j = 0; j < m.cols(); ++j)
      for (Index i = 0; i < m.rows(); ++i)
        if (!std::isfinite(m(i, j).real()) || !std::isfinite(m(i, j).imag()))
          throw InvalidArgument(name + ": expected finite entries, got a non-finite value at (" +
                                std::to_string(i) + ", " + std::to_string(j) + ")");
  }
}

void require_symmetric(const std::string& name, const Matrix& m, double rtol) {
  const Index n = require_square(name, m);
  const double scale = m.cwiseAbs().colwise().sum().maxCoeff();
  const double asym = (m - m.transpose()).cwiseAbs().colwise().sum().maxCoeff();
  if (asym > rtol * scale) {
    throw InvalidArgument(name + ": expected " + shape_string(n, n) +
                          " symmetric, got an asymmetry ‖M − Mᵀ‖₁ = " + std::to_string(asym) +
                          " (relative " + std::to_string(scale > 0 ? asym / scale : asym) + ")");
  }
}

}  // namespace poise
