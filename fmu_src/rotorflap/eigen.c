/*
 * eigen.c -- dense symmetric eigenproblems and LU, written for RotorFlap.
 *
 * The FMU must stay self-contained (libc + libm only, no LAPACK/BLAS), so
 * these O(n^3) routines are implemented here:
 *   - Householder reduction of a symmetric matrix to tridiagonal form with
 *     accumulation of the orthogonal transformation,
 *   - implicit-shift QL iteration on the tridiagonal matrix (plane rotations
 *     applied to the accumulated transformation),
 *   - Cholesky reduction of K x = lambda M x to standard form,
 *   - LU with partial pivoting for small dense systems.
 */
#include "eigen.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Reduce symmetric a (destroyed) to tridiagonal diag d[], off-diagonal
 * e[i] = T(i, i+1) (e[n-1] = 0), with a = Q T Q^T and Q^T returned in q. */
static void householder_tridiag(int n, double *a, double *d, double *e, double *q, double *v,
                                double *p)
{
    for (int i = 0; i < n; i++) {
        for (int j = 0; j < n; j++) q[i * n + j] = (i == j) ? 1.0 : 0.0;
    }
    for (int k = 0; k + 2 < n; k++) {
        double norm2 = 0.0;
        for (int i = k + 1; i < n; i++) norm2 += a[i * n + k] * a[i * n + k];
        if (norm2 == 0.0) continue;
        double x0 = a[(k + 1) * n + k];
        double alpha = (x0 >= 0.0) ? -sqrt(norm2) : sqrt(norm2);
        for (int i = 0; i <= k; i++) v[i] = 0.0;
        for (int i = k + 1; i < n; i++) v[i] = a[i * n + k];
        v[k + 1] -= alpha;
        double vtv = 0.0;
        for (int i = k + 1; i < n; i++) vtv += v[i] * v[i];
        if (vtv == 0.0) continue;
        double beta = 2.0 / vtv;
        /* p = beta * A22 v ; w = p - (beta/2)(v.p) v ; A22 -= v w^T + w v^T */
        double vp = 0.0;
        for (int i = k + 1; i < n; i++) {
            double s = 0.0;
            const double *row = a + (size_t)i * n;
            for (int j = k + 1; j < n; j++) s += row[j] * v[j];
            p[i] = beta * s;
            vp += v[i] * p[i];
        }
        double half = 0.5 * beta * vp;
        for (int i = k + 1; i < n; i++) p[i] -= half * v[i];
        for (int i = k + 1; i < n; i++) {
            double *row = a + (size_t)i * n;
            for (int j = k + 1; j < n; j++) row[j] -= v[i] * p[j] + p[i] * v[j];
        }
        a[(k + 1) * n + k] = alpha;
        a[k * n + k + 1] = alpha;
        for (int i = k + 2; i < n; i++) {
            a[i * n + k] = 0.0;
            a[k * n + i] = 0.0;
        }
        /* Q <- Q H, kept transposed: qt <- H qt, qt row j = column j of Q */
        for (int c = 0; c < n; c++) p[c] = 0.0;
        for (int j = k + 1; j < n; j++) {
            const double *row = q + (size_t)j * n;
            for (int c = 0; c < n; c++) p[c] += v[j] * row[c];
        }
        for (int j = k + 1; j < n; j++) {
            double *row = q + (size_t)j * n;
            double f = beta * v[j];
            for (int c = 0; c < n; c++) row[c] -= f * p[c];
        }
    }
    for (int i = 0; i < n; i++) {
        d[i] = a[i * n + i];
        e[i] = (i + 1 < n) ? a[i * n + i + 1] : 0.0;
    }
}

/* Implicit QL on the tridiagonal (d, e); rotations accumulated into the
 * rows of zt (n x n, row j = vector j, contiguous for cache efficiency);
 * zt may be NULL (eigenvalues only).  Returns 0 or EIG_NO_CONVERGENCE. */
static int tridiag_ql(int n, double *d, double *e, double *zt)
{
    for (int l = 0; l < n; l++) {
        int sweeps = 0;
        for (;;) {
            int m = l;
            while (m + 1 < n) {
                double dd = fabs(d[m]) + fabs(d[m + 1]);
                if (fabs(e[m]) <= DBL_EPSILON * dd) break;
                m++;
            }
            if (m == l) break;
            if (++sweeps > 60) return EIG_NO_CONVERGENCE;
            /* shift from the leading 2x2 block */
            double g = (d[l + 1] - d[l]) / (2.0 * e[l]);
            double r = hypot(g, 1.0);
            g = d[m] - d[l] + e[l] / (g + (g >= 0.0 ? r : -r));
            double s = 1.0, c = 1.0, p = 0.0;
            int i;
            int underflow = 0;
            for (i = m - 1; i >= l; i--) {
                double f = s * e[i];
                double b = c * e[i];
                r = hypot(f, g);
                e[i + 1] = r;
                if (r == 0.0) {
                    d[i + 1] -= p;
                    e[m] = 0.0;
                    underflow = 1;
                    break;
                }
                s = f / r;
                c = g / r;
                g = d[i + 1] - p;
                r = (d[i] - g) * s + 2.0 * c * b;
                p = s * r;
                d[i + 1] = g + p;
                g = c * r - b;
                if (zt) {
                    double *za = zt + (size_t)i * n, *zb = zt + (size_t)(i + 1) * n;
                    for (int k = 0; k < n; k++) {
                        double zi1 = zb[k];
                        zb[k] = s * za[k] + c * zi1;
                        za[k] = c * za[k] - s * zi1;
                    }
                }
            }
            if (underflow) continue;
            d[l] -= p;
            e[l] = g;
            e[m] = 0.0;
        }
    }
    return EIG_OK;
}

/* Householder tridiagonalization without accumulation: reflector k (acting
 * on indices k+1..n-1) is stored in a[i*n + k], i > k, with beta[k]
 * (beta = 0: identity).  d, e as in householder_tridiag. */
static void householder_tridiag_store(int n, double *a, double *d, double *e, double *beta,
                                      double *v, double *p)
{
    for (int k = 0; k < n; k++) beta[k] = 0.0;
    for (int k = 0; k + 2 < n; k++) {
        double norm2 = 0.0;
        for (int i = k + 1; i < n; i++) norm2 += a[i * n + k] * a[i * n + k];
        double x0 = a[(k + 1) * n + k];
        double alpha = (x0 >= 0.0) ? -sqrt(norm2) : sqrt(norm2);
        for (int i = k + 1; i < n; i++) v[i] = a[i * n + k];
        v[k + 1] -= alpha;
        double vtv = 0.0;
        for (int i = k + 1; i < n; i++) vtv += v[i] * v[i];
        e[k] = (norm2 == 0.0 || vtv == 0.0) ? x0 : alpha;
        if (norm2 == 0.0 || vtv == 0.0) {
            for (int i = k + 1; i < n; i++) a[i * n + k] = 0.0;
            continue;
        }
        double b = 2.0 / vtv;
        double vp = 0.0;
        for (int i = k + 1; i < n; i++) {
            double s = 0.0;
            const double *row = a + (size_t)i * n;
            for (int j = k + 1; j < n; j++) s += row[j] * v[j];
            p[i] = b * s;
            vp += v[i] * p[i];
        }
        double half = 0.5 * b * vp;
        for (int i = k + 1; i < n; i++) p[i] -= half * v[i];
        for (int i = k + 1; i < n; i++) {
            double *row = a + (size_t)i * n;
            for (int j = k + 1; j < n; j++) row[j] -= v[i] * p[j] + p[i] * v[j];
        }
        for (int i = k + 1; i < n; i++) a[i * n + k] = v[i];
        beta[k] = b;
    }
    for (int i = 0; i < n; i++) d[i] = a[i * n + i];
    if (n >= 2) e[n - 2] = a[(n - 1) * n + n - 2];
    e[n - 1] = 0.0;
}

/* Solve (T - s I) x = b for tridiagonal T (d, e) by Gaussian elimination with
 * partial pivoting; tiny pivots are replaced by tiny (inverse iteration). */
static void tridiag_shift_solve(int n, const double *d, const double *e, double s, double tiny,
                                double *U, double *mult, int *swp, double *b)
{
    double p = d[0] - s, q = (n > 1) ? e[0] : 0.0, r = 0.0;
    for (int i = 0; i + 1 < n; i++) {
        double lo = e[i], mid = d[i + 1] - s, hi = (i + 2 < n) ? e[i + 1] : 0.0;
        if (fabs(p) >= fabs(lo)) {
            if (p == 0.0) p = tiny;
            double m = lo / p;
            U[3 * i] = p;
            U[3 * i + 1] = q;
            U[3 * i + 2] = r;
            mult[i] = m;
            swp[i] = 0;
            p = mid - m * q;
            q = hi - m * r;
        } else {
            double m = p / lo;
            U[3 * i] = lo;
            U[3 * i + 1] = mid;
            U[3 * i + 2] = hi;
            mult[i] = m;
            swp[i] = 1;
            p = q - m * mid;
            q = r - m * hi;
        }
        r = 0.0;
    }
    if (p == 0.0) p = tiny;
    U[3 * (n - 1)] = p;
    U[3 * (n - 1) + 1] = 0.0;
    U[3 * (n - 1) + 2] = 0.0;
    for (int i = 0; i + 1 < n; i++) {
        if (swp[i]) {
            double t = b[i];
            b[i] = b[i + 1];
            b[i + 1] = t;
        }
        b[i + 1] -= mult[i] * b[i];
    }
    for (int i = n - 1; i >= 0; i--) {
        double t = b[i];
        if (i + 1 < n) t -= U[3 * i + 1] * b[i + 1];
        if (i + 2 < n) t -= U[3 * i + 2] * b[i + 2];
        b[i] = t / U[3 * i];
    }
}

/* Largest nvec eigenpairs of symmetric A (destroyed): lambda[n] all
 * eigenvalues ascending; Zt[j*n + i] = component i of the eigenvector of
 * lambda[n-1-j] (rows = vectors, descending eigenvalue).  Eigenvalues by QL,
 * vectors by inverse iteration on the tridiagonal form (orthogonalized
 * against the previous ones, which also separates repeated eigenvalues) and
 * the stored Householder reflectors.  O(4/3 n^3 + nvec n^2). */
static int eigen_sym_top(int n, double *A, int nvec, double *lambda, double *Zt)
{
    double *work = calloc((size_t)11 * (size_t)n, sizeof(double));
    int *swp = calloc((size_t)n, sizeof(int));
    if (!work || !swp) {
        free(work);
        free(swp);
        return EIG_NOMEM;
    }
    double *d = work, *e = work + n, *beta = work + 2 * n, *v = work + 3 * n, *p = work + 4 * n;
    double *dq = work + 5 * n, *eq = work + 6 * n, *U = work + 7 * n; /* U: 3n */
    double *mult = work + 10 * n;
    householder_tridiag_store(n, A, d, e, beta, v, p);
    memcpy(dq, d, (size_t)n * sizeof(double));
    memcpy(eq, e, (size_t)n * sizeof(double));
    int rc = tridiag_ql(n, dq, eq, NULL);
    if (rc == EIG_OK) {
        /* ascending sort of eigenvalues */
        for (int i = 1; i < n; i++) {
            double t = dq[i];
            int j = i - 1;
            while (j >= 0 && dq[j] > t) {
                dq[j + 1] = dq[j];
                j--;
            }
            dq[j + 1] = t;
        }
        memcpy(lambda, dq, (size_t)n * sizeof(double));
        double tnorm = 0.0;
        for (int i = 0; i < n; i++) {
            double t = fabs(d[i]) + fabs(e[i]) + (i > 0 ? fabs(e[i - 1]) : 0.0);
            if (t > tnorm) tnorm = t;
        }
        if (tnorm == 0.0) tnorm = 1.0;
        double tiny = 1e-300 + DBL_EPSILON * tnorm;
        for (int j = 0; j < nvec; j++) {
            double mu = lambda[n - 1 - j];
            double *z = Zt + (size_t)j * n;
            for (int i = 0; i < n; i++) z[i] = 1.0 + 0.37 * sin(1.3 * i + 0.7 * j);
            for (int it = 0; it < 4; it++) {
                tridiag_shift_solve(n, d, e, mu, tiny, U, mult, swp, z);
                for (int pass = 0; pass < 2; pass++) {
                    for (int k = 0; k < j; k++) {
                        const double *zk = Zt + (size_t)k * n;
                        double dot = 0.0;
                        for (int i = 0; i < n; i++) dot += zk[i] * z[i];
                        for (int i = 0; i < n; i++) z[i] -= dot * zk[i];
                    }
                }
                double nrm = 0.0;
                for (int i = 0; i < n; i++) nrm += z[i] * z[i];
                nrm = sqrt(nrm);
                if (!(nrm > 0.0)) {
                    rc = EIG_NO_CONVERGENCE;
                    break;
                }
                for (int i = 0; i < n; i++) z[i] /= nrm;
            }
            if (rc) break;
        }
        /* back-transform: z <- H_0 H_1 ... H_{n-3} z */
        for (int j = 0; j < nvec && rc == EIG_OK; j++) {
            double *z = Zt + (size_t)j * n;
            for (int k = n - 3; k >= 0; k--) {
                if (beta[k] == 0.0) continue;
                double s = 0.0;
                for (int i = k + 1; i < n; i++) s += A[(size_t)i * n + k] * z[i];
                s *= beta[k];
                for (int i = k + 1; i < n; i++) z[i] -= s * A[(size_t)i * n + k];
            }
        }
    }
    free(work);
    free(swp);
    return rc;
}

/* Sort eigenvalues ascending, permuting the rows of zt alike. */
static void sort_ascending(int n, double *d, double *zt)
{
    for (int i = 0; i + 1 < n; i++) {
        int kmin = i;
        for (int j = i + 1; j < n; j++)
            if (d[j] < d[kmin]) kmin = j;
        if (kmin != i) {
            double t = d[i];
            d[i] = d[kmin];
            d[kmin] = t;
            double *a = zt + (size_t)i * n, *b = zt + (size_t)kmin * n;
            for (int r = 0; r < n; r++) {
                t = a[r];
                a[r] = b[r];
                b[r] = t;
            }
        }
    }
}

static void transpose_in_place(int n, double *a)
{
    for (int i = 0; i < n; i++)
        for (int j = i + 1; j < n; j++) {
            double t = a[(size_t)i * n + j];
            a[(size_t)i * n + j] = a[(size_t)j * n + i];
            a[(size_t)j * n + i] = t;
        }
}

int eigen_sym(int n, double *A, double *lambda, double *Z)
{
    if (n <= 0 || !A || !lambda || !Z) return EIG_BAD_ARG;
    if (n == 1) {
        lambda[0] = A[0];
        Z[0] = 1.0;
        return EIG_OK;
    }
    double *work = calloc((size_t)3 * (size_t)n, sizeof(double));
    if (!work) return EIG_NOMEM;
    double *e = work, *v = work + n, *p = work + 2 * n;
    householder_tridiag(n, A, lambda, e, Z, v, p);
    int rc = tridiag_ql(n, lambda, e, Z);
    free(work);
    if (rc) return rc;
    sort_ascending(n, lambda, Z);
    transpose_in_place(n, Z);
    return EIG_OK;
}

/* Cholesky A = L L^T (lower triangle of L, upper part zeroed).  0 or -1. */
static int cholesky(int n, const double *A, double *L)
{
    memset(L, 0, (size_t)n * (size_t)n * sizeof(double));
    for (int j = 0; j < n; j++) {
        const double *lj = L + (size_t)j * n;
        double s = A[(size_t)j * n + j];
        for (int k = 0; k < j; k++) s -= lj[k] * lj[k];
        if (!(s > 0.0)) return -1;
        double ljj = sqrt(s);
        L[(size_t)j * n + j] = ljj;
        for (int i = j + 1; i < n; i++) {
            const double *li = L + (size_t)i * n;
            double t = A[(size_t)i * n + j];
            for (int k = 0; k < j; k++) t -= li[k] * lj[k];
            L[(size_t)i * n + j] = t / ljj;
        }
    }
    return 0;
}

/* B = L^-1 A L^-T for symmetric A (W is n x n scratch). */
static void congruence_inverse(int n, const double *L, const double *A, double *W, double *B)
{
    /* W = L^-1 A: forward substitution on all columns at once, row by row */
    for (int i = 0; i < n; i++) {
        double *wi = W + (size_t)i * n;
        memcpy(wi, A + (size_t)i * n, (size_t)n * sizeof(double));
        for (int k = 0; k < i; k++) {
            double lik = L[(size_t)i * n + k];
            if (lik == 0.0) continue;
            const double *wk = W + (size_t)k * n;
            for (int j = 0; j < n; j++) wi[j] -= lik * wk[j];
        }
        double inv = 1.0 / L[(size_t)i * n + i];
        for (int j = 0; j < n; j++) wi[j] *= inv;
    }
    /* B = L^-1 W^T */
    for (int i = 0; i < n; i++) {
        double *bi = B + (size_t)i * n;
        for (int j = 0; j < n; j++) bi[j] = W[(size_t)j * n + i];
        for (int k = 0; k < i; k++) {
            double lik = L[(size_t)i * n + k];
            if (lik == 0.0) continue;
            const double *bk = B + (size_t)k * n;
            for (int j = 0; j < n; j++) bi[j] -= lik * bk[j];
        }
        double inv = 1.0 / L[(size_t)i * n + i];
        for (int j = 0; j < n; j++) bi[j] *= inv;
    }
    for (int i = 0; i < n; i++)
        for (int j = i + 1; j < n; j++) {
            double s = 0.5 * (B[(size_t)i * n + j] + B[(size_t)j * n + i]);
            B[(size_t)i * n + j] = s;
            B[(size_t)j * n + i] = s;
        }
}

/*
 * Shifted-inverse formulation: with a shift sigma making Ks = K + sigma M
 * positive definite, Ks = L L^T and L^-1 M L^-T y = mu y, mu = 1/(lambda +
 * sigma), x = L^-T y / sqrt(mu).  A dense symmetric eigensolver has absolute
 * eigenvalue errors ~ eps * (largest eigenvalue); in this form the largest
 * eigenvalues are the lowest structural modes (the ones kept), so they keep
 * full relative accuracy even when stiff axial/torsion DOFs put the highest
 * structural eigenvalues 1e12 above them.  Rigid-body (lambda = 0) and mildly
 * negative (divergent) modes are handled by the shift.
 */
int eigen_gsym(int n, const double *K, const double *M, double *lambda, double *X)
{
    if (n <= 0 || !K || !M || !lambda || !X) return EIG_BAD_ARG;
    size_t nn = (size_t)n * (size_t)n;
    double *L = calloc(nn, sizeof(double));
    double *C = calloc(nn, sizeof(double));
    double *W = calloc(nn, sizeof(double));
    double *mu = calloc((size_t)n, sizeof(double));
    if (!L || !C || !W || !mu) {
        free(L);
        free(C);
        free(W);
        free(mu);
        return EIG_NOMEM;
    }
    int rc = EIG_OK;
    if (cholesky(n, M, L)) rc = EIG_NOT_POSDEF;
    double sigma = 0.0;
    if (rc == EIG_OK) {
        /* initial shift: a small fraction of the mean eigenvalue tr(K)/tr(M) */
        double trK = 0.0, trM = 0.0;
        for (int i = 0; i < n; i++) {
            trK += fabs(K[(size_t)i * n + i]);
            trM += M[(size_t)i * n + i];
        }
        double scale = (trK > 0.0) ? trK / trM : 1.0;
        sigma = 1e-8 * scale;
        int ok = 0;
        for (int attempt = 0; attempt < 40 && !ok; attempt++) {
            for (size_t k = 0; k < nn; k++) C[k] = K[k] + sigma * M[k];
            if (cholesky(n, C, L) == 0) ok = 1;
            else sigma = 4.0 * sigma + 1e-6 * scale; /* K + sigma M not positive definite */
        }
        if (!ok) rc = EIG_NOT_POSDEF;
    }
    if (rc == EIG_OK) {
        congruence_inverse(n, L, M, W, C);
        rc = eigen_sym(n, C, mu, W); /* mu ascending, W = Y */
    }
    if (rc == EIG_OK) {
        /* X = L^-T Y: back substitution, rows from the bottom */
        for (int i = n - 1; i >= 0; i--) {
            double *xi = X + (size_t)i * n;
            memcpy(xi, W + (size_t)i * n, (size_t)n * sizeof(double));
            for (int k = i + 1; k < n; k++) {
                double lki = L[(size_t)k * n + i];
                if (lki == 0.0) continue;
                const double *xk = X + (size_t)k * n;
                for (int j = 0; j < n; j++) xi[j] -= lki * xk[j];
            }
            double inv = 1.0 / L[(size_t)i * n + i];
            for (int j = 0; j < n; j++) xi[j] *= inv;
        }
        /* reverse the order (largest mu = lowest lambda first), M-normalize */
        double *tmp = W;
        for (int j = 0; j < n; j++) {
            int src = n - 1 - j;
            double m = mu[src];
            double scale = (m > 0.0) ? 1.0 / sqrt(m) : 0.0;
            lambda[j] = (m > 0.0) ? 1.0 / m - sigma : HUGE_VAL;
            for (int i = 0; i < n; i++) tmp[(size_t)i * n + j] = X[(size_t)i * n + src] * scale;
        }
        memcpy(X, tmp, nn * sizeof(double));
    }
    free(L);
    free(C);
    free(W);
    free(mu);
    return rc;
}

int eigen_gsym_lowest(int n, const double *K, const double *M, int nvec, double *lambda,
                      double *X)
{
    if (n <= 0 || nvec < 1 || nvec > n || !K || !M || !lambda || !X) return EIG_BAD_ARG;
    size_t nn = (size_t)n * (size_t)n;
    double *L = calloc(nn, sizeof(double));
    double *C = calloc(nn, sizeof(double));
    double *W = calloc(nn, sizeof(double));
    double *mu = calloc((size_t)n, sizeof(double));
    if (!L || !C || !W || !mu) {
        free(L);
        free(C);
        free(W);
        free(mu);
        return EIG_NOMEM;
    }
    int rc = EIG_OK;
    if (cholesky(n, M, L)) rc = EIG_NOT_POSDEF;
    double sigma = 0.0;
    if (rc == EIG_OK) {
        /* initial shift: a small fraction of the mean eigenvalue tr(K)/tr(M) */
        double trK = 0.0, trM = 0.0;
        for (int i = 0; i < n; i++) {
            trK += fabs(K[(size_t)i * n + i]);
            trM += M[(size_t)i * n + i];
        }
        double scale = (trK > 0.0) ? trK / trM : 1.0;
        sigma = 1e-8 * scale;
        int ok = 0;
        for (int attempt = 0; attempt < 40 && !ok; attempt++) {
            for (size_t k = 0; k < nn; k++) C[k] = K[k] + sigma * M[k];
            if (cholesky(n, C, L) == 0) ok = 1;
            else sigma = 4.0 * sigma + 1e-6 * scale; /* K + sigma M not positive definite */
        }
        if (!ok) rc = EIG_NOT_POSDEF;
    }
    if (rc == EIG_OK) {
        congruence_inverse(n, L, M, W, C);
        rc = eigen_sym_top(n, C, nvec, mu, W); /* W rows: y of the nvec largest mu */
    }
    if (rc == EIG_OK) {
        /* x_j = L^-T y_j / sqrt(mu): back substitution, X[i*nvec + j] */
        for (int j = 0; j < nvec; j++) {
            double *y = W + (size_t)j * n;
            for (int i = n - 1; i >= 0; i--) {
                double t = y[i];
                for (int k = i + 1; k < n; k++) t -= L[(size_t)k * n + i] * y[k];
                y[i] = t / L[(size_t)i * n + i];
            }
            double m = mu[n - 1 - j];
            double sc = (m > 0.0) ? 1.0 / sqrt(m) : 0.0;
            for (int i = 0; i < n; i++) X[(size_t)i * nvec + j] = y[i] * sc;
        }
        for (int j = 0; j < n; j++) {
            double m = mu[n - 1 - j];
            lambda[j] = (m > 0.0) ? 1.0 / m - sigma : HUGE_VAL;
        }
    }
    free(L);
    free(C);
    free(W);
    free(mu);
    return rc;
}

int lu_factor(int n, double *A, int *piv)
{
    int singular = 0;
    for (int k = 0; k < n; k++) {
        int pr = k;
        double big = fabs(A[(size_t)k * n + k]);
        for (int i = k + 1; i < n; i++) {
            double t = fabs(A[(size_t)i * n + k]);
            if (t > big) {
                big = t;
                pr = i;
            }
        }
        piv[k] = pr;
        if (pr != k) {
            for (int j = 0; j < n; j++) {
                double t = A[(size_t)k * n + j];
                A[(size_t)k * n + j] = A[(size_t)pr * n + j];
                A[(size_t)pr * n + j] = t;
            }
        }
        double pivot = A[(size_t)k * n + k];
        if (pivot == 0.0) {
            if (!singular) singular = k + 1;
            continue;
        }
        for (int i = k + 1; i < n; i++) {
            double f = A[(size_t)i * n + k] / pivot;
            A[(size_t)i * n + k] = f;
            if (f == 0.0) continue;
            for (int j = k + 1; j < n; j++) A[(size_t)i * n + j] -= f * A[(size_t)k * n + j];
        }
    }
    return singular;
}

void lu_solve(int n, const double *LU, const int *piv, double *b)
{
    for (int k = 0; k < n; k++) {
        if (piv[k] != k) {
            double t = b[k];
            b[k] = b[piv[k]];
            b[piv[k]] = t;
        }
    }
    for (int i = 1; i < n; i++) {
        double s = b[i];
        for (int j = 0; j < i; j++) s -= LU[(size_t)i * n + j] * b[j];
        b[i] = s;
    }
    for (int i = n - 1; i >= 0; i--) {
        double s = b[i];
        for (int j = i + 1; j < n; j++) s -= LU[(size_t)i * n + j] * b[j];
        b[i] = s / LU[(size_t)i * n + i];
    }
}

/* C = A B for n x n row-major matrices (C must not alias A or B) */
static void mat_mul(int n, const double *A, const double *B, double *C)
{
    for (int i = 0; i < n; i++) {
        double *c = C + (size_t)i * n;
        for (int j = 0; j < n; j++) c[j] = 0.0;
        for (int k = 0; k < n; k++) {
            const double a = A[(size_t)i * n + k];
            if (a == 0.0) continue;
            const double *b = B + (size_t)k * n;
            for (int j = 0; j < n; j++) c[j] += a * b[j];
        }
    }
}

int mat_expm(int n, const double *A, double *E)
{
    const size_t nn = (size_t)n * n;
    double *X = calloc(3 * nn, sizeof *X);
    if (!X) return 1;
    double *T = X + nn, *U = T + nn;
    /* scaling: the 1-norm of A / 2^s at most 1/2 */
    double norm = 0.0;
    for (int j = 0; j < n; j++) {
        double c = 0.0;
        for (int i = 0; i < n; i++) c += fabs(A[(size_t)i * n + j]);
        norm = fmax(norm, c);
    }
    if (!isfinite(norm)) {
        free(X);
        return 1;
    }
    int s = 0;
    while (norm > 0.5 && s < 200) {
        norm *= 0.5;
        s++;
    }
    const double scale = ldexp(1.0, -s);
    for (size_t k = 0; k < nn; k++) X[k] = A[k] * scale;
    /* Taylor polynomial of degree 18 by Horner: E = I + X (I + X/2 (I + X/3 (...))); with
     * |X| <= 1/2 the remainder is below 0.5^19 / 19! ~ 2e-23, under round-off */
    for (size_t k = 0; k < nn; k++) E[k] = 0.0;
    for (int i = 0; i < n; i++) E[(size_t)i * n + i] = 1.0;
    for (int m = 18; m >= 1; m--) {
        mat_mul(n, X, E, T);
        for (size_t k = 0; k < nn; k++) E[k] = T[k] / m;
        for (int i = 0; i < n; i++) E[(size_t)i * n + i] += 1.0;
    }
    for (int q = 0; q < s; q++) { /* squaring: exp(A) = exp(A / 2^s)^(2^s) */
        mat_mul(n, E, E, U);
        memcpy(E, U, nn * sizeof *E);
    }
    free(X);
    for (size_t k = 0; k < nn; k++)
        if (!isfinite(E[k])) return 1;
    return 0;
}
