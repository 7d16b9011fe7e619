// Internal: Fortran LAPACK prototypes and thin C++ helpers used by the linalg layer.
//
// The Fortran interface is declared here (32-bit integers, as in Debian's reference LAPACK and
// OpenBLAS builds; hidden string-length arguments last, gfortran convention), so the layer needs
// no LAPACKE.
#pragma once

#include <cstddef>

#include "poise/core/types.h"

extern "C" {
// Fortran LOGICAL is a 4-byte int.
using poise_lapack_selctg = int (*)(const double*, const double*, const double*);
using poise_lapack_select2 = int (*)(const double*, const double*);

void dgges_(const char* jobvsl, const char* jobvsr, const char* sort, poise_lapack_selctg selctg,
            const int* n, double* a, const int* lda, double* b, const int* ldb, int* sdim,
            double* alphar, double* alphai, double* beta, double* vsl, const int* ldvsl,
            double* vsr, const int* ldvsr, double* work, const int* lwork, int* bwork, int* info,
            std::size_t, std::size_t, std::size_t);
void dgebal_(const char* job, const int* n, double* a, const int* lda, int* ilo, int* ihi,
             double* scale, int* info, std::size_t);
void dgees_(const char* jobvs, const char* sort, poise_lapack_select2 select, const int* n,
            double* a, const int* lda, int* sdim, double* wr, double* wi, double* vs,
            const int* ldvs, double* work, const int* lwork, int* bwork, int* info, std::size_t,
            std::size_t);
void dtrsyl_(const char* trana, const char* tranb, const int* isgn, const int* m, const int* n,
             const double* a, const int* lda, const double* b, const int* ldb, double* c,
             const int* ldc, double* scale, int* info, std::size_t, std::size_t);
void dgeev_(const char* jobvl, const char* jobvr, const int* n, double* a, const int* lda,
            double* wr, double* wi, double* vl, const int* ldvl, double* vr, const int* ldvr,
            double* work, const int* lwork, int* info, std::size_t, std::size_t);
}

namespace poise::detail {

/// Real Schur form A = U T Uᵀ (LAPACK dgees, T in standardized quasi-triangular form).
/// Returns the LAPACK info (0 on success).
int real_schur(const Matrix& A, Matrix& T, Matrix& U);

/// Eigenvalues of a general real square matrix (LAPACK dgeev, no vectors); info in @p info.
CVector eigenvalues(const Matrix& A, int* info = nullptr);

}  // namespace poise::detail
