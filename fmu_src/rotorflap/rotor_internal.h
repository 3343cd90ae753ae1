/* rotor_internal.h -- shared between rotor.c (dynamics, loads) and
 * rotor_trim.c (inflow update, revolution bookkeeping, wind-tunnel trim). */
#ifndef ROTOR_INTERNAL_H
#define ROTOR_INTERNAL_H

#include "rotor.h"

typedef struct {
    double thrust;    /* aerodynamic force along z, N */
    double rollM;     /* sum Fz * x * sin(psi) */
    double pitchM;    /* -sum Fz * x * cos(psi) */
    double torque;    /* -sum Fy * x */
    double hinge;     /* aerodynamic hinge moment, N m */
    int clamped;
    /* the first clamped look-up: r/R, Mach, angle of attack (rad), flap deflection (rad) */
    double clampR, clampMach, clampAlpha, clampDelta;
} BladeAeroSums;

/* modal sum of one shape component */
static inline double msum(const BladeShape *sh, int comp, const double *q, int nm)
{
    double v = 0.0;
    for (int k = 0; k < nm; k++) v += sh->q[k][comp] * q[k];
    return v;
}

/* inflow states over one step of length h from the blades' aerodynamic sums */
void rotor_inflow_update(Rotor *r, const RotorParams *p, const RotorInputs *in,
                         const BladeAeroSums *sums, double h);

/* per-revolution averages (CT, first-harmonic flapping) and the trim update */
void rotor_revolution_bookkeeping(Rotor *r, const RotorParams *p, const RotorInputs *in,
                                  const BladeAeroSums *sums, double psi1, double h);

#endif
