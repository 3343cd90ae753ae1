/*
 * eigen.h -- small dense linear algebra written for the FMU (no LAPACK: the
 * FMU must stand alone with libc/libm only).
 *
 * All matrices are row-major, n x n, A[i*n + j].
 */
#ifndef RF_EIGEN_H
#define RF_EIGEN_H

/* Return codes */
enum {
    EIG_OK = 0,
    EIG_NOT_POSDEF = 1, /* Cholesky of M failed (M not positive definite) */
    EIG_NO_CONVERGENCE = 2, /* implicit QL did not converge in 60 sweeps per eigenvalue */
    EIG_NOMEM = 3,
    EIG_BAD_ARG = 4
};

/* Standard symmetric eigenproblem A z = lambda z.  A (n x n) is destroyed.
 * lambda[n] ascending; Z[i*n + j] = component i of the unit eigenvector j.
 * Householder tridiagonalization + implicit QL with Wilkinson-type shift. */
int eigen_sym(int n, double *A, double *lambda, double *Z);

/* Generalized symmetric-definite problem K x = lambda M x (K symmetric, M
 * symmetric positive definite; neither is modified).  lambda[n] ascending;
 * X[i*n + j] = component i of eigenvector j, M-normalized (X^T M X = I).
 * Method: shift sigma > -lambda_min (chosen internally), Cholesky
 * K + sigma M = L L^T, eigen_sym(L^-1 M L^-T) -> mu = 1/(lambda + sigma),
 * x = L^-T y / sqrt(mu): the lowest modes keep full relative accuracy.
 * The highest eigenvalues lose accuracy (absolute error ~ eps/mu_min). */
int eigen_gsym(int n, const double *K, const double *M, double *lambda, double *X);

/* As eigen_gsym, but only the eigenvectors of the nvec lowest eigenvalues
 * (1 <= nvec <= n): lambda[n] all eigenvalues ascending, X is n x nvec,
 * X[i*nvec + j] = component i of eigenvector j (M-normalized).  Vectors by
 * inverse iteration on the tridiagonal form: O(n^3) with a ~3x smaller
 * constant than eigen_gsym. */
int eigen_gsym_lowest(int n, const double *K, const double *M, int nvec, double *lambda,
                      double *X);

/* Dense LU with partial pivoting, in place.  Returns 0, or k+1 if the pivot
 * of column k is exactly zero (singular).  piv[n] records the row swaps. */
int lu_factor(int n, double *A, int *piv);

/* Solves A x = b with the factors of lu_factor; b is overwritten by x. */
void lu_solve(int n, const double *LU, const int *piv, double *b);

/* Matrix exponential E = exp(A) of an n x n row-major matrix by scaling and squaring of a
 * degree-18 Taylor polynomial (the scaled 1-norm at most 1/2).  Returns 0, or 1 on a
 * non-finite input or result or when out of memory. */
int mat_expm(int n, const double *A, double *E);

#endif
