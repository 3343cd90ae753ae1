/* wake_rig.h -- the rigid rotor that drives the free-wake module in the benchmark drivers
 * (wake_driver.c, wake_periodicity.c): blades of the MDART radius, straight lifting lines in
 * the hub plane from the root cut-out e to the radius R, np equal segments, points at their
 * midpoints, bound circulation G (uniform) or G * 1.5 r / R (linear, the same thrust). */
#ifndef WAKE_RIG_H
#define WAKE_RIG_H

#include <math.h>

#include "wake.h"

static inline void wake_rig_blades(WakeInputs *in, int nb, int np, double R, double e,
                                   double psi0, double G, int linear)
{
    const double PI = 3.14159265358979323846;
    for (int b = 0; b < nb; b++) {
        const double psi = psi0 + 2 * PI * b / nb, cp = cos(psi), sp = sin(psi);
        for (int s = 0; s <= np; s++) {
            const double x = e + (R - e) * s / np;
            in->ex[b][s] = x * cp;
            in->ey[b][s] = x * sp;
            in->ez[b][s] = 0;
        }
        for (int s = 0; s < np; s++) {
            const double x = e + (R - e) * (s + 0.5) / np;
            in->px[b][s] = x * cp;
            in->py[b][s] = x * sp;
            in->pz[b][s] = 0;
            in->gamma[b][s] = linear ? G * 1.5 * x / R : G;
        }
    }
}

#endif
