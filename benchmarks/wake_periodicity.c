/* wake_periodicity.c -- is the free wake periodic when its loads are?  The wake module
 * (fmu_src/rotorflap/wake.c) alone, driven like the rotor drives it (360 calls per revolution)
 * by a rigid 5-blade MDART rotor with prescribed bound circulation (Gamma ~ r, C_T = 0.0059) in
 * forward flight.  Prints, once per revolution, the rms change of the tip-vortex nodes since
 * the last revolution (all blades, and by quarter of the wake age), the largest node speed,
 * and the mean and 5/rev amplitude of the r-weighted induced velocity at the blades.
 * docs/WAKE.md, "Low-speed wake".  Build and run (rf_config.h from a CMake build):
 *   gcc -O2 -fno-math-errno -std=c11 -Ifmu_src/rotorflap -Ibuild/generated \
 *       benchmarks/wake_periodicity.c fmu_src/rotorflap/wake.c -lm -o /tmp/wake_periodicity
 *   /tmp/wake_periodicity MU ALPHA_DEG STEP_DEG TURNS FAR_TURNS REVS VISCOSITY */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "wake.h"
#include "wake_rig.h"

static WakeConfig c;
static WakeState ws;
static WakeInputs in;
static double px[WK_MAX_BLADES][WK_MAX_NODES], py[WK_MAX_BLADES][WK_MAX_NODES],
    pz[WK_MAX_BLADES][WK_MAX_NODES];

int main(int argc, char **argv)
{
    if (argc < 8) {
        fprintf(stderr, "usage: %s MU ALPHA_DEG STEP_DEG TURNS FAR_TURNS REVS VISCOSITY\n",
                argv[0]);
        return 2;
    }
    const double PI = 3.14159265358979323846, R = 5.1816, Om = 41.05, chord = 0.255, e = 0.259;
    const double mu = atof(argv[1]), al = atof(argv[2]) * PI / 180, dpsi = atof(argv[3]) * PI / 180;
    const double turns = atof(argv[4]), farTurns = atof(argv[5]), visc = atof(argv[7]);
    const int revs = atoi(argv[6]), np = 20;
    c.nb = 5 <= WK_MAX_BLADES ? 5 : WK_MAX_BLADES;
    c.nPts = np;
    c.dpsi = dpsi;
    c.nNodes = (int)lround(turns * 2 * PI / dpsi) + 1;
    if (c.nNodes > WK_MAX_NODES || c.nNodes < 4) return 2;
    c.nFar = (int)lround(farTurns * 2 * PI / dpsi);
    c.nearAge = PI / 6;
    c.nNear = (int)ceil(c.nearAge / dpsi - 1e-9);
    c.omega = Om;
    c.rc0sq = pow(0.1 * chord, 2);
    c.rcBoundSq = pow(0.5 * chord, 2);
    c.coreGrowth = 4 * WK_ALPHA_L * visc * 1.4607e-5 / Om;
    c.tipStrength = 1;
    c.refSpeed = Om * R;
    c.refLength = R;
    c.gammaTau = 3.0 * PI / 180.0 / Om;
    const double CT = 0.0059, G0 = 2 * PI * CT * Om * R * R / c.nb;
    const double vi = CT / (2 * sqrt(mu * mu + 0.0025)) * Om * R;
    in.vinf[0] = mu * Om * R * cos(al);
    in.vinf[2] = -mu * Om * R * sin(al);
    const int spr = 360;
    double a5c = 0, a5s = 0, am = 0;
    for (int n = 0; n <= spr * revs; n++) {
        const double t = n * 2 * PI / spr / Om;
        wake_rig_blades(&in, c.nb, np, R, e, Om * t, G0, 1);
        if (n == 0) {
            wake_init(&ws, &c, &in, vi, G0, 0);
            continue;
        }
        if (wake_update(&ws, &c, &in, t)) {
            fprintf(stderr, "diverged at t = %g s\n", t);
            return 1;
        }
        double wm = 0;
        for (int b = 0; b < c.nb; b++)
            for (int s = 0; s < np; s++) wm += ws.w[b][s][2] * (s + 0.5);
        wm /= c.nb * np * np / 2.0;
        a5c += wm * cos(5 * Om * t);
        a5s += wm * sin(5 * Om * t);
        am += wm;
        if (n % spr) continue;
        double q[4] = {0}, d2 = 0;
        int qm[4] = {0}, m = 0;
        for (int b = 0; b < c.nb; b++)
            for (int k = 0; k < c.nNodes; k++) {
                const double d = pow(ws.tx[b][k] - px[b][k], 2) + pow(ws.ty[b][k] - py[b][k], 2) +
                                 pow(ws.tz[b][k] - pz[b][k], 2);
                q[4 * k / c.nNodes] += d;
                qm[4 * k / c.nNodes]++;
                d2 += d;
                m++;
                px[b][k] = ws.tx[b][k];
                py[b][k] = ws.ty[b][k];
                pz[b][k] = ws.tz[b][k];
            }
        printf("rev %3d  change %.4f R  by age quarter %.4f %.4f %.4f %.4f R  max speed %.1f m/s"
               "  mean w %.4f  5/rev %.4f m/s\n",
               n / spr, sqrt(d2 / m) / R, sqrt(q[0] / qm[0]) / R, sqrt(q[1] / qm[1]) / R,
               sqrt(q[2] / qm[2]) / R, sqrt(q[3] / qm[3]) / R, ws.maxSpeed, am / spr,
               2 * hypot(a5c, a5s) / spr);
        a5c = a5s = am = 0;
    }
    return 0;
}
