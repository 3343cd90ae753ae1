/*
 * inflow.c -- uniform momentum, Drees linear and Pitt-Peters dynamic inflow.
 * Signs and sources: inflow.h and docs/AERODYNAMICS.md.
 */
#include "inflow.h"

#include <math.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#define INFLOW_EPS 1e-9

double inflow_at(const InflowState *s, double rR, double psi)
{
    return s->lambda0 + s->lambdaC * rR * cos(psi) + s->lambdaS * rR * sin(psi);
}

double inflow_momentum(double CT, double mu, double alphaDisk)
{
    if (!isfinite(CT) || !isfinite(mu) || !isfinite(alphaDisk)) return NAN;
    const double lc = mu * tan(alphaDisk); /* free-stream part through the disk */
    if (CT == 0.0) return lc;
    /* start from hover momentum plus the free-stream part, then Newton on
     * f(l) = l - lc - CT / (2 sqrt(mu^2 + l^2)) */
    double l = lc + copysign(sqrt(0.5 * fabs(CT)), CT);
    if (mu > 0.0) {
        /* high-speed estimate is a safer start when mu dominates */
        const double lhi = lc + CT / (2.0 * sqrt(mu * mu + lc * lc + INFLOW_EPS));
        if (mu > sqrt(0.5 * fabs(CT))) l = lhi;
    }
    for (int it = 0; it < 100; ++it) {
        const double r2 = mu * mu + l * l;
        const double r = sqrt(r2);
        if (r < INFLOW_EPS) { l += copysign(1e-6, CT); continue; }
        const double f = l - lc - CT / (2.0 * r);
        const double df = 1.0 + CT * l / (2.0 * r2 * r);
        double step = (fabs(df) > 1e-12) ? f / df : f;
        /* damp large steps (keeps the iteration on the branch it started on) */
        const double lim = 0.5 * fabs(l) + 1e-3;
        if (step > lim) step = lim;
        if (step < -lim) step = -lim;
        l -= step;
        if (fabs(step) < 1e-14 * (1.0 + fabs(l))) break;
    }
    return l;
}

/* wake skew angle from the disk normal, tan(chi) = mu / lambda */
static double skew_angle(double mu, double lambda)
{
    return atan2(fabs(mu), fmax(lambda, INFLOW_EPS));
}

void inflow_drees(double CT, double mu, double alphaDisk, InflowState *out)
{
    const double l = inflow_momentum(CT, mu, alphaDisk);
    const double li = l - mu * tan(alphaDisk); /* induced part */
    const double chi = skew_angle(mu, l);
    double kx = 0.0;
    if (sin(chi) > 1e-9) kx = (4.0 / 3.0) * (1.0 - cos(chi) - 1.8 * mu * mu) / sin(chi);
    const double ky = -2.0 * mu;
    out->lambda0 = l;
    out->lambdaC = kx * li;
    out->lambdaS = ky * li;
}

void inflow_pitt_peters_rates(const InflowState *s, double CT, double CL, double CM, double mu,
                              double alphaDisk, InflowState *rate)
{
    /* apparent masses, Pitt & Peters (1981): uniform 128/(75 pi), first
     * harmonics 16/(45 pi) (positive here: the pitch equation is written
     * for the nose-down moment, see docs/AERODYNAMICS.md) */
    const double m0 = 128.0 / (75.0 * M_PI);
    const double m1 = 16.0 / (45.0 * M_PI);
    const double lc = mu * tan(alphaDisk);
    const double l = s->lambda0;  /* total inflow */
    const double li = l - lc;     /* induced */
    const double VT = sqrt(mu * mu + l * l);
    const double V = (VT > INFLOW_EPS) ? (mu * mu + l * (l + li)) / VT : 0.0;
    const double chi = skew_angle(mu, l);
    const double k = (15.0 * M_PI / 64.0) * tan(0.5 * chi);
    const double d = 4.0 * cos(chi) / (1.0 + cos(chi));
    const double g = 4.0 / (1.0 + cos(chi));
    /* steady relation (lambda_i0, lambdaC) = A * (CT / VT, CMd / V), CMd = -CM,
     * A = [[1/2, -k], [k, d]];  lambdaS = g CL / V.  Invert for the loads
     * that the current inflow is in equilibrium with. */
    const double det = 0.5 * d + k * k;
    const double ctv = (d * li + k * s->lambdaC) / det;      /* CT/VT */
    const double cmv = (-k * li + 0.5 * s->lambdaC) / det;    /* CMd/V */
    const double CTeq = ctv * VT;
    const double CMdeq = cmv * V;
    const double CLeq = s->lambdaS * V / g;
    rate->lambda0 = (CT - CTeq) / m0;
    rate->lambdaC = (-CM - CMdeq) / m1;
    rate->lambdaS = (CL - CLeq) / m1;
}
