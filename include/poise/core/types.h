/// @file
/// Matrix and vector types used throughout poise (Eigen, column-major, dynamic size).
#pragma once

#include <Eigen/Dense>
#include <complex>

#include "poise/core/eigen_instances.h"

namespace poise {

using Matrix = Eigen::MatrixXd;        ///< real matrix (double)
using Vector = Eigen::VectorXd;        ///< real column vector (double)
using CMatrix = Eigen::MatrixXcd;      ///< complex matrix (`std::complex<double>` entries)
using CVector = Eigen::VectorXcd;      ///< complex column vector
using Complex = std::complex<double>;  ///< complex scalar
using Index = Eigen::Index;            ///< signed index and size type (std::ptrdiff_t)

}  // namespace poise
