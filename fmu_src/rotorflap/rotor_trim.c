/*
 * rotor_trim.c -- inflow state update, per-revolution bookkeeping and the
 * wind-tunnel trim (collective to the target CT/sigma, cyclic to zero
 * first-harmonic flapping) of the assembled rotor.
 */
#include "rotor_internal.h"

#include <math.h>
#include <string.h>

#define PI 3.14159265358979323846

/* inflow update over one step from the blade aerodynamic sums */
void rotor_inflow_update(Rotor *r, const RotorParams *p, const RotorInputs *in,
                          const BladeAeroSums *sums, double h)
{
    if (p->rho <= 0.0) return;
    const double R = p->radius, Om = p->omega;
    const double q = p->rho * PI * R * R * (Om * R) * (Om * R);
    double T = 0.0, L = 0.0, Mm = 0.0;
    for (int b = 0; b < RF_NB; b++) {
        T += sums[b].thrust;
        L += sums[b].rollM;
        Mm += sums[b].pitchM;
    }
    const double CT = T / q, CL = L / (q * R), CM = Mm / (q * R);
    const double dpsi = Om * h;
    const double mu = in->advanceRatio, ad = in->shaftAngle;
    if (p->inflowModel == INFLOW_PITT_PETERS) {
        InflowState rate;
        inflow_pitt_peters_rates(&r->inflow, CT, CL, CM, mu, ad, &rate);
        r->inflow.lambda0 += dpsi * rate.lambda0;
        r->inflow.lambdaC += dpsi * rate.lambdaC;
        r->inflow.lambdaS += dpsi * rate.lambdaS;
        r->ctFiltered = CT;
        r->clFiltered = CL;
        r->cmFiltered = CM;
    } else {
        /* quasi-steady momentum inflow on the thrust low-passed over about a
         * quarter revolution (breaks the algebraic loop, keeps Nb/rev out) */
        double a = fmin(1.0, dpsi / (0.5 * PI));
        r->ctFiltered += a * (CT - r->ctFiltered);
        if (p->inflowModel == INFLOW_DREES)
            inflow_drees(r->ctFiltered, mu, ad, &r->inflow);
        else {
            r->inflow.lambda0 = inflow_momentum(r->ctFiltered, mu, ad);
            r->inflow.lambdaC = r->inflow.lambdaS = 0.0;
        }
    }
}

/* Lock number and flapping-frequency based trim Jacobian (rigid blade). */
static void trim_update(Rotor *r, const RotorParams *p, const RotorInputs *in)
{
    const double R = p->radius;
    double Ib = 0.0;
    for (int s = 0; s < p->nStations; s++) {
        double x = r->stX[s] - p->blade.rootOffset;
        Ib += r->stProps[s].mass * x * x * r->stW[s];
    }
    const double a = (r->airfoil.model == AIRFOIL_ANALYTIC) ? r->airfoil.liftSlope : 5.73;
    const double gam = p->rho * a * p->chord * pow(R, 4) / fmax(Ib, 1e-9);
    double nu2 = 1.0;
    for (int k = 0; k < r->nm; k++)
        if (r->modal.type[k] == MODE_FLAP) {
            nu2 = pow(r->modal.freq[k] / p->omega, 2);
            break;
        }
    const double mu = in->advanceRatio;
    const double g = gam / 8.0, dlt = nu2 - 1.0;
    /* flapping response to cyclic: [dlt g; -g dlt][b1c; b1s] = g [th1c; th1s (1 + 1.5 mu^2)...] */
    const double det = dlt * dlt + g * g;
    /* d(b1c,b1s)/d(th1c,th1s) = inv([[dlt, g],[-g, dlt]]) * g */
    double J11 = g * dlt / det, J12 = -g * g / det;
    double J21 = g * g / det, J22 = g * dlt / det;
    const double dCTs = a / 6.0 * (1.0 + 1.5 * mu * mu) * 0.5; /* inflow roughly halves it */
    const double ctsErr = r->lastCTsigma - p->trimTargetCTsigma;
    r->theta0 -= p->trimGain * ctsErr / dCTs;
    /* solve J [d1c d1s] = -[b1c b1s] */
    const double dj = J11 * J22 - J12 * J21;
    double d1c = -(J22 * r->lastB1c - J12 * r->lastB1s) / dj;
    double d1s = -(-J21 * r->lastB1c + J11 * r->lastB1s) / dj;
    r->theta1c += p->trimGain * d1c;
    r->theta1s += p->trimGain * d1s;
    r->trimIterations++;
}

void rotor_revolution_bookkeeping(Rotor *r, const RotorParams *p, const RotorInputs *in,
                                   const BladeAeroSums *sums, double psi1, double h)
{
    /* accumulate CT and blade-1 tip flapping harmonics over the revolution */
    const double R = p->radius, Om = p->omega;
    const double q = p->rho * PI * R * R * (Om * R) * (Om * R);
    double T = 0.0;
    for (int b = 0; b < RF_NB; b++) T += sums[b].thrust;
    const double beta = msum(&r->tipShape, SH_W, r->b[0].z, r->nm) / (R - p->blade.rootOffset);
    const double dpsi = Om * h;
    r->revAccCT += (q > 0 ? T / q : 0.0) * dpsi;
    r->revAccB1c += beta * cos(psi1) * dpsi;
    r->revAccB1s += beta * sin(psi1) * dpsi;
    r->revAccN += dpsi;
    if (r->revAccN >= 2.0 * PI * (1.0 - 1e-9)) {
        r->lastCTsigma = r->revAccCT / r->revAccN / r->sigma;
        r->lastB1c = r->revAccB1c / PI * (2.0 * PI / r->revAccN);
        r->lastB1s = r->revAccB1s / PI * (2.0 * PI / r->revAccN);
        r->revAccCT = r->revAccB1c = r->revAccB1s = r->revAccN = 0.0;
        r->revIndex++;
        if (p->trimMode == 1) {
            double res = fmax(fabs(r->lastCTsigma / p->trimTargetCTsigma - 1.0),
                              fmax(fabs(r->lastB1c), fabs(r->lastB1s)) / (PI / 180.0) * 1e-2);
            r->trimResidual = res;
            r->trimConverged = res < p->trimTolerance;
            r->revInTrimBlock++;
            if (r->revInTrimBlock >= p->trimRevsPerUpdate) {
                r->revInTrimBlock = 0;
                if (!r->trimConverged) trim_update(r, p, in);
            }
        }
    }
}

