/* wake_driver.c -- the free-wake module (fmu_src/rotorflap/wake.c) alone on a rigid hovering
 * rotor with uniform bound circulation (MDART radius and speed, C_T = 0.0059), stepped at
 * 360 calls per revolution like the rotor does.  Prints the CPU seconds per revolution.
 *   wake_driver NB AZIMUTH_STEP_DEG TURNS FAR_TURNS REVS */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "wake.h"
#include "wake_rig.h"

static WakeConfig c;
static WakeState ws;
static WakeInputs in;

int main(int argc, char **argv)
{
    if (argc < 6) {
        fprintf(stderr, "usage: %s NB AZIMUTH_STEP_DEG TURNS FAR_TURNS REVS\n", argv[0]);
        return 2;
    }
    const double PI = 3.14159265358979323846, R = 5.1816, Om = 41.05, chord = 0.255, e = 0.259;
    c.nb = atoi(argv[1]);
    const double dpsi = atof(argv[2]) * PI / 180.0, turns = atof(argv[3]);
    const int revs = atoi(argv[5]), np = 20;
    if (c.nb < 1 || c.nb > WK_MAX_BLADES) return 2;
    c.nPts = np;
    c.dpsi = dpsi;
    c.nNodes = (int)lround(turns * 2 * PI / dpsi) + 1;
    if (c.nNodes > WK_MAX_NODES) return 2;
    c.nFar = (int)lround(atof(argv[4]) * 2 * PI / dpsi);
    c.nearAge = PI / 6;
    c.nNear = (int)ceil(c.nearAge / dpsi - 1e-9);
    c.omega = Om;
    c.rc0sq = pow(0.1 * chord, 2);
    c.rcBoundSq = pow(0.5 * chord, 2);
    c.coreGrowth = 4 * WK_ALPHA_L * 1000 * 1.4607e-5 / Om;
    c.tipStrength = 1;
    c.refSpeed = Om * R;
    c.refLength = R;
    c.gammaTau = 3.0 * PI / 180.0 / Om;
    const double CT = 0.0059, G = 2 * PI * CT * Om * R * R / c.nb, vi = sqrt(CT / 2) * Om * R;
    const int steps = 360 * revs;
    clock_t t0 = 0;
    for (int n = 0; n <= steps; n++) {
        const double t = n * 2 * PI / 360 / Om;
        wake_rig_blades(&in, c.nb, np, R, e, Om * t, G, 0);
        if (n == 0) {
            wake_init(&ws, &c, &in, vi, G, 0);
            t0 = clock();
        } else if (wake_update(&ws, &c, &in, t)) {
            fprintf(stderr, "diverged at t = %g s\n", t);
            return 1;
        }
    }
    printf("%.6f\n", (double)(clock() - t0) / CLOCKS_PER_SEC / revs);
    return 0;
}
