/// @file
/// Matrix and vector types used throughout poise (Eigen, column-major, dynamic size).
#pragma once

#include <complex>

#include <Eigen/Dense>

namespace poise {

using Matrix = Eigen::MatrixXd;
using Vector = Eigen::VectorXd;
using CMatrix = Eigen::MatrixXcd;
using CVector = Eigen::VectorXcd;
using Complex = std::complex<double>;
using Index = Eigen::Index;

}  // namespace poise
