/*
 * rotor_wake.c -- adaptor between the rotor (rotor.h) and the free-vortex wake module
 * (wake.h, inflow.model = 5): the blades' deflected lifting lines, bound circulation and the
 * free stream in; the distributed inflow Rotor.lamDist and its first-harmonic fit out.
 * docs/WAKE.md.
 */
#include "rotor_internal.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define PI 3.14159265358979323846
#define WAKE_GAMMA_TAU_DEG 3.0 /* circulation filter time constant, deg of azimuth (wake.h) */
#define WAKE_NU 1.4607e-5 /* kinematic viscosity of air, ISA sea level, m^2/s */


int rotor_wake_check(const RotorParams *p, char *err, size_t errlen)
{
    const double step = 2.0 * PI / p->stepsPerRev, dpsi = p->wakeAzimuthStep;
    CHECK(isfinite(dpsi) && dpsi >= step * (1.0 - 1e-9) && dpsi <= PI / 6.0 * (1.0 + 1e-12),
           "wake.azimuthStep = %g rad (%g deg): allowed range [%g, %g] rad (the rotor step "
           "2 pi/solver.stepsPerRev to 30 deg)",
           dpsi, dpsi * 180.0 / PI, step, PI / 6.0);
    const double ratio = dpsi / step;
    CHECK(fabs(ratio - lround(ratio)) < 1e-6,
           "wake.azimuthStep = %g rad (%g deg): allowed values are whole multiples of the "
           "rotor step 2 pi/solver.stepsPerRev = %g deg",
           dpsi, dpsi * 180.0 / PI, step * 180.0 / PI);
    CHECK(isfinite(p->wakeTurns) && p->wakeTurns >= 1.0 && p->wakeTurns <= 20.0,
           "wake.turns = %g: allowed range [1, 20]", p->wakeTurns);
    const long nodes = lround(p->wakeTurns * 2.0 * PI / dpsi) + 1;
    CHECK(nodes <= WK_MAX_NODES,
           "wake.turns = %g with wake.azimuthStep = %g deg needs %ld tip-vortex nodes: at most "
           "%d allowed (fewer turns or a larger wake.azimuthStep)",
           p->wakeTurns, dpsi * 180.0 / PI, nodes, WK_MAX_NODES);
    CHECK(isfinite(p->wakeCoreRadius) && p->wakeCoreRadius > 0.0 && p->wakeCoreRadius <= 2.0,
           "wake.coreRadius = %g: allowed range (0, 2] (initial core radius, fraction of the "
           "chord)",
           p->wakeCoreRadius);
    CHECK(isfinite(p->wakeViscosity) && p->wakeViscosity >= 1.0 && p->wakeViscosity <= 1e5,
           "wake.viscosity = %g: allowed range [1, 1e5] (eddy-viscosity coefficient delta; 1 "
           "= laminar)",
           p->wakeViscosity);
    CHECK(isfinite(p->wakeTipStrength) && p->wakeTipStrength >= 0.0 && p->wakeTipStrength <= 1.0,
           "wake.tipStrength = %g: allowed range [0, 1]", p->wakeTipStrength);
    CHECK(isfinite(p->wakeNearAge) && p->wakeNearAge > 0.0 && p->wakeNearAge <= PI / 2.0,
           "wake.nearAge = %g rad: allowed range (0, pi/2]", p->wakeNearAge);
    CHECK(isfinite(p->wakeFarTurns) && p->wakeFarTurns >= 0.0 && p->wakeFarTurns <= 10.0,
           "wake.farTurns = %g: allowed range [0, 10]", p->wakeFarTurns);
    CHECK(p->wakeDiskProbe >= 0 && p->wakeDiskProbe <= 16,
           "wake.diskProbe = %d: allowed range [0, 16] (probe lines per gap between blades)",
           p->wakeDiskProbe);
    return 0;
}

static void wake_config(const Rotor *r, const RotorParams *p, WakeConfig *c)
{
    memset(c, 0, sizeof(*c));
    c->nb = RF_NB;
    c->nPts = p->nStations;
    c->dpsi = p->wakeAzimuthStep;
    c->nNodes = (int)lround(p->wakeTurns * 2.0 * PI / c->dpsi) + 1;
    const int per = (int)lround(2.0 * PI / c->dpsi);
    c->nFar = c->nNodes - 1 >= per ? (int)lround(p->wakeFarTurns * per) : 0;
    c->nearAge = p->wakeNearAge;
    c->nNear = (int)ceil(p->wakeNearAge / c->dpsi - 1e-9);
    if (c->nNear < 1) c->nNear = 1;
    if (c->nNear > WK_MAX_NEAR) c->nNear = WK_MAX_NEAR;
    c->omega = p->omega;
    const double rc0 = p->wakeCoreRadius * p->chord;
    c->rc0sq = rc0 * rc0;
    c->rcBoundSq = fmax(c->rc0sq, 0.25 * p->chord * p->chord);
    c->coreGrowth = 4.0 * WK_ALPHA_L * p->wakeViscosity * WAKE_NU / p->omega;
    c->tipStrength = p->wakeTipStrength;
    c->refSpeed = p->omega * p->radius;
    c->refLength = p->radius;
    c->gammaTau = WAKE_GAMMA_TAU_DEG * PI / 180.0 / p->omega;
    c->diskLines = p->wakeDiskProbe;
    (void)r;
}

/* A deserialized state's wake: its configuration (the loop bounds) must be the one the
 * parameters give, bit for bit, and its nodes finite (rotor_state.c). */
int rotor_wake_check_state(const Rotor *r, const RotorParams *p, char *err, size_t errlen)
{
    WakeConfig c;
    wake_config(r, p, &c);
    if (memcmp(&c, &r->wakeCfg, sizeof(c)) != 0) {
        snprintf(err, errlen, "free-wake configuration in the state (%d nodes, %d far, %d near "
                 "per blade) does not follow the wake.* parameters (%d, %d, %d)",
                 r->wakeCfg.nNodes, r->wakeCfg.nFar, r->wakeCfg.nNear, c.nNodes, c.nFar, c.nNear);
        return 1;
    }
    const WakeState *w = &r->wake;
    if (w->steps < 0 || !isfinite(w->tLast)) {
        snprintf(err, errlen, "free-wake state: step count %ld, last step time %g: invalid",
                 w->steps, w->tLast);
        return 1;
    }
    for (int b = 0; b < c.nb; b++)
        for (int k = 0; k < c.nNodes + c.nFar && k < WK_MAX_NODES; k++)
            if (!isfinite(w->tx[b][k]) || !isfinite(w->ty[b][k]) || !isfinite(w->tz[b][k]) ||
                !isfinite(w->tg[b][k])) {
                snprintf(err, errlen, "free-wake state: blade %d node %d not finite", b + 1,
                         k + 1);
                return 1;
            }
    return 0;
}

/* the blades' lifting lines (flap deflection and precone), circulation and the free stream */
static void wake_inputs(const Rotor *r, const RotorParams *p, const RotorInputs *in,
                        const BladeAeroSums *sums, double gamma0, double psi1, WakeInputs *wi)
{
    const int ns = p->nStations, nm = r->nm;
    const double R = p->radius, VR = in->advanceRatio * p->omega * R;
    const double cb = cos(p->precone), sb = sin(p->precone);
    memset(wi, 0, sizeof(*wi));
    wi->vinf[0] = VR;
    wi->vinf[1] = 0.0;
    wi->vinf[2] = -VR * tan(in->shaftAngle);
    for (int b = 0; b < RF_NB; b++) {
        const double psi = psi1 + 2.0 * PI * b / RF_NB, c = cos(psi), s = sin(psi);
        const double *z = r->b[b].z;
        double w[RF_MAX_STATIONS];
        for (int j = 0; j < ns; j++) {
            w[j] = msum(&r->stShape[j], SH_W, z, nm);
            const double x = r->stX[j];
            wi->px[b][j] = x * cb * c;
            wi->py[b][j] = x * cb * s;
            wi->pz[b][j] = x * sb + w[j];
            wi->gamma[b][j] = sums ? sums[b].gamma[j] : (r->stX[j] <= p->tipLoss * R ? gamma0 : 0.0);
        }
        if (sums && p->flapEnabled) {
            /* the flap points' circulation increments onto the stations by overlap: Gauss point
             * g stands for the g-th piece [a, a + w_g) of the flap span (the weights partition
             * it); station j gets increment x overlap / its width, which keeps the integral of
             * Gamma dr and does not jump when a station boundary crosses a Gauss point */
            double a = p->flapMidspan * R - 0.5 * p->flapSpan;
            for (int g = 0; g < RF_FLAP_POINTS; g++) {
                const double lo = a, hi = a + r->fpW[g], dg = sums[b].gamma[RF_MAX_STATIONS + g];
                a = hi;
                for (int j = 0; j < ns; j++) {
                    const double ov = fmin(hi, r->stX[j] + 0.5 * r->stW[j]) -
                                      fmax(lo, r->stX[j] - 0.5 * r->stW[j]);
                    if (ov > 0.0) wi->gamma[b][j] += dg * ov / r->stW[j];
                }
            }
        }
        for (int e = 0; e <= ns; e++) {
            double x, we;
            if (e == ns) {
                x = R;
                we = msum(&r->tipShape, SH_W, z, nm);
            } else {
                x = r->stX[e] - 0.5 * r->stW[e];
                const int j0 = e > 0 ? e - 1 : 0, j1 = e > 0 ? e : 1;
                we = w[j0] + (w[j1] - w[j0]) * (x - r->stX[j0]) / (r->stX[j1] - r->stX[j0]);
            }
            wi->ex[b][e] = x * cb * c;
            wi->ey[b][e] = x * cb * s;
            wi->ez[b][e] = x * sb + we;
        }
    }
}

/* Rotor.lamDist from the wake's induced velocity, and its first-harmonic fit */
static void wake_to_inflow(Rotor *r, const RotorParams *p, const RotorInputs *in, double psi1)
{
    const int ns = p->nStations;
    const double R = p->radius, OR = p->omega * R, lc = in->advanceRatio * tan(in->shaftAngle);
    double s0 = 0, w0 = 0, sc = 0, wc = 0, ss = 0, wsn = 0;
    for (int b = 0; b < RF_NB; b++) {
        const double psi = psi1 + 2.0 * PI * b / RF_NB, c = cos(psi), s = sin(psi);
        for (int j = 0; j < ns; j++) {
            const double lam = lc - r->wake.w[b][j][2] / OR;
            r->lamDist[b][j] = lam;
            const double x = r->stX[j] / R, wt = r->stX[j] * r->stW[j];
            s0 += wt * lam;
            w0 += wt;
            sc += wt * x * c * lam;
            wc += wt * x * x * c * c;
            ss += wt * x * s * lam;
            wsn += wt * x * x * s * s;
        }
        for (int g = 0; g < RF_FLAP_POINTS; g++) {
            const double x = r->fpX[g];
            int j = 0;
            while (j < ns - 2 && r->stX[j + 1] < x) j++;
            const double f = (x - r->stX[j]) / (r->stX[j + 1] - r->stX[j]);
            r->lamDist[b][RF_MAX_STATIONS + g] =
                r->lamDist[b][j] + f * (r->lamDist[b][j + 1] - r->lamDist[b][j]);
        }
    }
    r->inflow.lambda0 = s0 / w0;
    r->inflow.lambdaC = wc > 0 ? sc / wc : 0.0;
    r->inflow.lambdaS = wsn > 0 ? ss / wsn : 0.0;
}

void rotor_wake_init(Rotor *r, const RotorParams *p, const RotorInputs *in)
{
    wake_config(r, p, &r->wakeCfg);
    const double R = p->radius, Om = p->omega;
    const double lc = in->advanceRatio * tan(in->shaftAngle);
    const double vi = (r->inflow.lambda0 - lc) * Om * R;
    /* uniform circulation of the initial thrust: T = Nb rho Gamma Omega R^2 / 2 */
    const double ct0 = r->ctFiltered;
    const double gamma0 = 2.0 * PI * ct0 * Om * R * R / RF_NB;
    WakeInputs wi;
    wake_inputs(r, p, in, NULL, gamma0, 0.0, &wi);
    wake_init(&r->wake, &r->wakeCfg, &wi, vi, p->wakeTipStrength * gamma0, 0.0);
    wake_to_inflow(r, p, in, 0.0);
}

int rotor_wake_update(Rotor *r, const RotorParams *p, const RotorInputs *in,
                      const BladeAeroSums *sums, double psi1, char *err, size_t errlen)
{
    WakeInputs wi;
    wake_inputs(r, p, in, sums, 0.0, psi1, &wi);
    const int rc = wake_update(&r->wake, &r->wakeCfg, &wi, psi1 / p->omega);
    if (rc == 2) {
        snprintf(err, errlen, "free wake: out of memory for the source lists");
        return 1;
    }
    if (rc) {
        snprintf(err, errlen,
                 "the free wake (inflow.model = 5) diverged at t = %g s (node speed %g m/s, "
                 "rotor tip speed %g m/s): increase wake.coreRadius (%g) or wake.viscosity (%g), "
                 "reduce wake.turns (%g), or check the inputs (trim, advance ratio)",
                 r->time, r->wake.maxSpeed, p->omega * p->radius, p->wakeCoreRadius,
                 p->wakeViscosity, p->wakeTurns);
        return 1;
    }
    wake_to_inflow(r, p, in, psi1);
    return 0;
}
