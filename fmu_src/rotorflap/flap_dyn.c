/*
 * flap_dyn.c -- section matrices of the trailing-edge-flap / blade inertial
 * coupling (see flap_dyn.h and docs/FLAP_DERIVATION.md).
 *
 * The closed forms live in flap_dyn_generated.h, written by
 * `python tools/derive_flap.py --emit-c` from the SymPy derivation; this file
 * only clears the output and calls the generated routine.  Only the flap row
 * and column (index FQ_D) are nonzero: every term of Delta L involves delta_f.
 */
#include "flap_dyn.h"

#include <math.h>
#include <string.h>

#include "flap_dyn_generated.h"

void flap_section_matrices(double x, double theta, double precone, double d, double s_f,
                           double i_f, double omega, FlapSectionMatrices *out)
{
    if (out == NULL) {
        return;
    }
    memset(out, 0, sizeof *out);
    flap_generated_fill(x, theta, precone, d, s_f, i_f, omega, out);
}

void flap_section_coupling(double x, double theta, double precone, double d, double s_f,
                           double i_f, double omega, FlapSectionMatrices *out)
{
    for (int i = 0; i < FQ_N; i++) {
        out->M[i][FQ_D] = out->M[FQ_D][i] = 0.0;
        out->G[i][FQ_D] = out->G[FQ_D][i] = 0.0;
        out->K[i][FQ_D] = out->K[FQ_D][i] = 0.0;
    }
    out->F[FQ_D] = 0.0;
    flap_generated_fill(x, theta, precone, d, s_f, i_f, omega, out);
}

/* The W-row entries alone (generated beside flap_generated_fill from the same
 * subexpressions; tests/test_flap_dyn.py checks them bit for bit against
 * flap_section_matrices) */
void flap_vertical_coupling(double theta, double precone, double s_f, double omega, double *m,
                            double *g, double *k)
{
    flap_generated_vertical(theta, precone, s_f, omega, m, g, k);
}
