/*
 * test_blade_fe.c -- standalone C checks of eigen.c and blade_fe.c (no Python).
 * Build: gcc -std=c11 -O2 -I<dir with rf_config.h> -Ifmu_src/rotorflap \
 *        tests/c/test_blade_fe.c fmu_src/rotorflap/blade_fe.c fmu_src/rotorflap/eigen.c -lm
 * Exit status 0 = all checks passed.  References: closed-form Euler-Bernoulli
 * cantilever (beta L = 1.875104, 4.694091), Wright et al. 1982 rotating beam
 * (13.1702 at Omega* = 12), algebraic identities (K X = M X Lambda, X^T M X = I,
 * A x = b).
 */
#include "blade_fe.h"
#include "eigen.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

static int failures = 0;

static void check(int ok, const char *what, double got, double want)
{
    printf("%-52s %s  got %.10g  want %.10g\n", what, ok ? "ok  " : "FAIL", got, want);
    if (!ok) failures++;
}

static double rnd(unsigned *s)
{
    *s = *s * 1103515245u + 12345u;
    return ((*s >> 8) & 0xffff) / 65536.0 - 0.5;
}

static void test_eigen(int n, int degenerate)
{
    unsigned seed = 11u + (unsigned)n;
    int nv = n < 8 ? n : 8;
    double *K = calloc((size_t)n * n, sizeof(double)), *M = calloc((size_t)n * n, sizeof(double));
    double *B = calloc((size_t)n * n, sizeof(double)), *lam = calloc((size_t)n, sizeof(double));
    double *lam2 = calloc((size_t)n, sizeof(double)), *X = calloc((size_t)n * n, sizeof(double));
    double *X2 = calloc((size_t)n * nv, sizeof(double));
    for (int i = 0; i < n * n; i++) B[i] = rnd(&seed);
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) {
            double s = 0.0;
            for (int k = 0; k < n; k++) s += B[i * n + k] * B[j * n + k];
            M[i * n + j] = s + (i == j ? n : 0.0);
        }
    for (int i = 0; i < n; i++)
        for (int j = 0; j <= i; j++) K[i * n + j] = K[j * n + i] = rnd(&seed);
    if (degenerate) { /* K = 3 M + e0 e0^T: n-1 eigenvalues exactly 3 */
        for (int i = 0; i < n * n; i++) K[i] = 3.0 * M[i];
        K[0] += 1.0;
    }
    int rc1 = eigen_gsym(n, K, M, lam, X);
    int rc2 = eigen_gsym_lowest(n, K, M, nv, lam2, X2);
    double res = 0.0, orth = 0.0, dl = 0.0;
    for (int j = 0; j < nv; j++) {
        dl = fmax(dl, fabs(lam[j] - lam2[j]) / (1.0 + fabs(lam[j])));
        for (int i = 0; i < n; i++) {
            double kx = 0.0, mx = 0.0;
            for (int k = 0; k < n; k++) {
                kx += K[i * n + k] * X2[k * nv + j];
                mx += M[i * n + k] * X2[k * nv + j];
            }
            res = fmax(res, fabs(kx - lam2[j] * mx));
        }
        for (int l = 0; l < nv; l++) {
            double s = 0.0;
            for (int i = 0; i < n; i++)
                for (int k = 0; k < n; k++) s += X2[i * nv + j] * M[i * n + k] * X2[k * nv + l];
            orth = fmax(orth, fabs(s - (j == l ? 1.0 : 0.0)));
        }
    }
    char name[96];
    snprintf(name, sizeof name, "eigen n=%d%s: return codes", n, degenerate ? " degenerate" : "");
    check(rc1 == 0 && rc2 == 0, name, rc1 + rc2, 0);
    snprintf(name, sizeof name, "eigen n=%d%s: residual |KX - MX L|", n, degenerate ? " deg." : "");
    check(res < 1e-9 * n, name, res, 0);
    snprintf(name, sizeof name, "eigen n=%d%s: |X^T M X - I|", n, degenerate ? " deg." : "");
    check(orth < 1e-10, name, orth, 0);
    snprintf(name, sizeof name, "eigen n=%d%s: full vs lowest eigenvalues", n,
             degenerate ? " deg." : "");
    check(dl < 1e-12, name, dl, 0);
    /* LU: solve M x = M 1 */
    int *piv = calloc((size_t)n, sizeof(int));
    double *b = calloc((size_t)n, sizeof(double));
    for (int i = 0; i < n; i++)
        for (int k = 0; k < n; k++) b[i] += M[i * n + k];
    int lrc = lu_factor(n, M, piv);
    lu_solve(n, M, piv, b);
    double err = 0.0;
    for (int i = 0; i < n; i++) err = fmax(err, fabs(b[i] - 1.0));
    snprintf(name, sizeof name, "lu n=%d: |x - 1|", n);
    check(lrc == 0 && err < 1e-12, name, err, 0);
    free(K), free(M), free(B), free(lam), free(lam2), free(X), free(X2), free(piv), free(b);
}

static void test_blade(void)
{
    static BladeProps p;
    static BladeModal m;
    char err[RF_ERRLEN];
    p.n = 2;
    p.r[0] = 0.0;
    p.r[1] = 1.0;
    for (int i = 0; i < 2; i++) {
        p.mass[i] = 1.0;
        p.EI_flap[i] = 1.0;
        p.EI_lag[i] = 50.0;
        p.GJ[i] = 1.0;
        p.EA[i] = 1e6;
        p.I_polar[i] = 1e-6;
    }
    BladeConfig c = {0};
    c.radius = 1.0;
    c.rootType = ROOT_CANTILEVER;
    c.nElements = 12;
    c.nModes = 3;
    int rc = blade_modal_analysis(&p, &c, &m, err, sizeof err);
    check(rc == 0 && fabs(m.freq[0] / (1.875104 * 1.875104) - 1.0) < 1e-5,
          "non-rotating cantilever flap 1 (beta L)^2", m.freq[0], 1.875104 * 1.875104);
    check(rc == 0 && fabs(m.freq[1] / (4.694091 * 4.694091) - 1.0) < 1e-4,
          "non-rotating cantilever flap 2 (beta L)^2", m.freq[1], 4.694091 * 4.694091);
    c.omega = 12.0;
    rc = blade_modal_analysis(&p, &c, &m, err, sizeof err);
    check(rc == 0 && fabs(m.freq[0] / 13.1702 - 1.0) < 1e-4, "rotating cantilever flap 1 (Wright)",
          m.freq[0], 13.1702);
    c.nElements = 0;
    rc = blade_modal_analysis(&p, &c, &m, err, sizeof err);
    printf("  error message: %s\n", err);
    check(rc != 0, "nElements = 0 rejected", rc, 1);
}

int main(void)
{
    test_eigen(1, 0);
    test_eigen(7, 0);
    test_eigen(60, 0);
    test_eigen(60, 1);
    test_eigen(150, 0);
    test_blade();
    printf("%d failure(s)\n", failures);
    return failures ? 1 : 0;
}
