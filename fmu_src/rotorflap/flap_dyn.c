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
