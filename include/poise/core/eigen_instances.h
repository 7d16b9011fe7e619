/// @file
/// Eigen's dense decompositions on poise's matrix types, compiled once, in poise_core
/// (src/core/eigen_instances.cc), instead of in every translation unit that uses them.
///
/// The factorization routines of Eigen's decompositions (LU, QR, SVD, Cholesky, the eigenvalue
/// solvers) are templates, instantiated and optimized anew in each file that calls them: 2–8 s
/// of compile time each at -O3. The explicit instantiation declarations below make every file
/// that includes types.h call the one copy in poise_core instead (docs/benchmarks.md, "Build
/// time"). Only the routines' compilation moves; what they compute and how fast is unchanged.
/// A decomposition of another matrix type, or eigen-solvers fed an expression rather than a
/// matrix, are instantiated in place as usual.
#pragma once

#include <Eigen/Dense>

/// @cond POISE_EIGEN_INSTANCES
#ifdef POISE_EIGEN_INSTANTIATE
#define POISE_EIGEN_INSTANCE template  // src/core/eigen_instances.cc: the definitions
#else
#define POISE_EIGEN_INSTANCE extern template
#endif

namespace Eigen {
POISE_EIGEN_INSTANCE void PartialPivLU<MatrixXd>::compute();
POISE_EIGEN_INSTANCE void PartialPivLU<MatrixXcd>::compute();
POISE_EIGEN_INSTANCE void FullPivLU<MatrixXd>::computeInPlace();
POISE_EIGEN_INSTANCE void HouseholderQR<MatrixXd>::computeInPlace();
POISE_EIGEN_INSTANCE void HouseholderQR<MatrixXcd>::computeInPlace();
POISE_EIGEN_INSTANCE void ColPivHouseholderQR<MatrixXd>::computeInPlace();
POISE_EIGEN_INSTANCE void ColPivHouseholderQR<MatrixXcd>::computeInPlace();
POISE_EIGEN_INSTANCE void CompleteOrthogonalDecomposition<MatrixXd>::computeInPlace();
POISE_EIGEN_INSTANCE JacobiSVD<MatrixXd>& JacobiSVD<MatrixXd>::compute(const MatrixXd&,
                                                                       unsigned int);
POISE_EIGEN_INSTANCE JacobiSVD<MatrixXcd>& JacobiSVD<MatrixXcd>::compute(const MatrixXcd&,
                                                                         unsigned int);
POISE_EIGEN_INSTANCE LLT<MatrixXd>& LLT<MatrixXd>::compute(const EigenBase<MatrixXd>&);
POISE_EIGEN_INSTANCE LDLT<MatrixXd>& LDLT<MatrixXd>::compute(const EigenBase<MatrixXd>&);
POISE_EIGEN_INSTANCE EigenSolver<MatrixXd>& EigenSolver<MatrixXd>::compute(
    const EigenBase<MatrixXd>&, bool);
POISE_EIGEN_INSTANCE SelfAdjointEigenSolver<MatrixXd>& SelfAdjointEigenSolver<MatrixXd>::compute(
    const EigenBase<MatrixXd>&, int);
POISE_EIGEN_INSTANCE RealSchur<MatrixXd>& RealSchur<MatrixXd>::compute(const EigenBase<MatrixXd>&,
                                                                       bool);
}  // namespace Eigen

#undef POISE_EIGEN_INSTANCE
/// @endcond
