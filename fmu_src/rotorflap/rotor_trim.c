/*
 * rotor_trim.c -- inflow state update, per-revolution bookkeeping and the
 * wind-tunnel trim (collective to the target CT/sigma, cyclic to zero
 * first-harmonic flapping) of the assembled rotor.
 */
#include "rotor_internal.h"

#include <math.h>
#include <string.h>

#define PI 3.14159265358979323846
/* collective change that makes the trim rebuild the modes (0.05 deg) */
#define MODES_RETUNE (0.05 * PI / 180.0)

/* inflow update over one step from the blade aerodynamic sums */
int rotor_inflow_predict(Rotor *r, const RotorParams *p, const RotorInputs *in, double h,
                         InflowState *start)
{
    if (p->scheme < RF_SCHEME_EXACT || p->inflowModel != INFLOW_PITT_PETERS || p->rho <= 0.0)
        return 0;
    *start = r->inflow;
    InflowState rate;
    inflow_pitt_peters_rates(&r->inflow, r->ctFiltered, r->clFiltered, r->cmFiltered,
                             in->advanceRatio, in->shaftAngle, &rate);
    const double dpsi = p->omega * h;
    r->inflow.lambda0 += dpsi * rate.lambda0;
    r->inflow.lambdaC += dpsi * rate.lambdaC;
    r->inflow.lambdaS += dpsi * rate.lambdaS;
    return 1;
}

int rotor_inflow_update(Rotor *r, const RotorParams *p, const RotorInputs *in,
                        const BladeAeroSums *sums, double h, double psi1,
                        const InflowState *start, char *err, size_t errlen)
{
    if (p->rho <= 0.0) return 0;
    if (p->inflowModel == INFLOW_FREE_WAKE)
        return rotor_wake_update(r, p, in, sums, psi1, err, errlen);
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
    if (p->inflowModel == INFLOW_PETERS_HE) {
        r->ctFiltered = CT;
        r->clFiltered = CL;
        r->cmFiltered = CM;
        return rotor_ph_update(r, p, in, sums, h, psi1, err, errlen);
    }
    if (p->inflowModel == INFLOW_PITT_PETERS) {
        InflowState rate;
        inflow_pitt_peters_rates(&r->inflow, CT, CL, CM, mu, ad, &rate);
        if (start) { /* Heun: the mean of the rates at the start and at the predicted end */
            InflowState rate0;
            inflow_pitt_peters_rates(start, r->ctFiltered, r->clFiltered, r->cmFiltered, mu, ad,
                                     &rate0);
            r->inflow.lambda0 = start->lambda0 + 0.5 * dpsi * (rate0.lambda0 + rate.lambda0);
            r->inflow.lambdaC = start->lambdaC + 0.5 * dpsi * (rate0.lambdaC + rate.lambdaC);
            r->inflow.lambdaS = start->lambdaS + 0.5 * dpsi * (rate0.lambdaS + rate.lambdaS);
        } else {
            r->inflow.lambda0 += dpsi * rate.lambda0;
            r->inflow.lambdaC += dpsi * rate.lambdaC;
            r->inflow.lambdaS += dpsi * rate.lambdaS;
        }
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
    return 0;
}

/*
 * Trim Jacobian of the rigid articulated blade (hinge at the root, flap
 * frequency nu from the first flap mode, Lock number gamma, hub-plane
 * harmonic balance, docs/TRIM.md).  The flapping equation, ' = d/dpsi,
 *   beta'' + g8 (1 + 4/3 mu s) beta' + (nu^2 + gamma (mu c/6 + mu^2 s c/4)) beta
 *        = gamma (theta (1/8 + mu s/3 + mu^2 s^2/4) - lambda (1/6 + mu s/4)) + ...,
 * s = sin(psi), c = cos(psi), g8 = gamma/8, is projected onto 1, cos, sin
 * (Galerkin over psi) with beta = beta0 + beta1c c + beta1s s; the thrust
 *   CT/sigma = (a/2) <theta (1/3 + mu s + mu^2 s^2) - (1/2 + mu s)(lambda + mu beta c)
 *              - (1/3 + mu s/2) beta'>
 * and the inflow lambda(CT) of momentum theory close the loop.  Returns
 * J[i][j] = d y_i / d x_j, y = (CT/sigma, beta1c, beta1s), x = (theta0,
 * theta1c, theta1s).  Quadrature over psi with 72 points (exact for the
 * trigonometric polynomials involved).
 */
#define TRIM_NPSI 72

static int solve3(double A[3][3], double b[3])
{
    /* Gaussian elimination with partial pivoting; b is overwritten by the solution */
    for (int k = 0; k < 3; k++) {
        int piv = k;
        for (int i = k + 1; i < 3; i++)
            if (fabs(A[i][k]) > fabs(A[piv][k])) piv = i;
        if (fabs(A[piv][k]) < 1e-300) return 1;
        if (piv != k) {
            for (int j = 0; j < 3; j++) {
                double t = A[k][j];
                A[k][j] = A[piv][j];
                A[piv][j] = t;
            }
            double t = b[k];
            b[k] = b[piv];
            b[piv] = t;
        }
        for (int i = k + 1; i < 3; i++) {
            double f = A[i][k] / A[k][k];
            for (int j = k; j < 3; j++) A[i][j] -= f * A[k][j];
            b[i] -= f * b[k];
        }
    }
    for (int k = 2; k >= 0; k--) {
        for (int j = k + 1; j < 3; j++) b[k] -= A[k][j] * b[j];
        b[k] /= A[k][k];
    }
    return 0;
}

static void trim_jacobian(const Rotor *r, const RotorParams *p, const RotorInputs *in,
                          double J[3][3])
{
    const double R = p->radius, e = p->blade.rootOffset;
    double Ib = 0.0;
    for (int s = 0; s < p->nStations; s++) {
        double x = r->stX[s] - e;
        Ib += r->stProps[s].mass * x * x * r->stW[s];
    }
    double a = (r->airfoil.model == AIRFOIL_ANALYTIC) ? r->airfoil.liftSlope : 5.73;
    {
        /* Prandtl-Glauert at three-quarter radius (both section models are compressible) */
        double m75 = fmin(0.9, 0.75 * p->omega * R / p->soundSpeed);
        a /= sqrt(1.0 - m75 * m75);
    }
    const double gam = p->rho * a * p->chord * pow(R, 4) / fmax(Ib, 1e-12);
    double nu2 = 1.0;
    for (int k = 0; k < r->nm; k++)
        if (r->modal.type[k] == MODE_FLAP) {
            nu2 = pow(r->modal.freq[k] / p->omega, 2);
            break;
        }
    const double mu = in->advanceRatio;
    /* Galerkin matrices: A beta = gam (Bth theta + Bl lambda) */
    double A[3][3] = {{0}}, Bth[3][3] = {{0}}, Bl[3] = {0};
    /* thrust: CTs = (a/2)(cth . theta + cb . beta + cl lambda) */
    double cth[3] = {0}, cb[3] = {0};
    const double cl = -0.5;
    for (int n = 0; n < TRIM_NPSI; n++) {
        const double psi = 2.0 * PI * n / TRIM_NPSI, s = sin(psi), c = cos(psi);
        const double w = 1.0 / TRIM_NPSI;
        const double phi[3] = {1.0, c, s}, dphi[3] = {0.0, -s, c}, ddphi[3] = {0.0, -c, -s};
        const double test[3] = {1.0, 2.0 * c, 2.0 * s};
        const double damp = gam / 8.0 * (1.0 + 4.0 / 3.0 * mu * s);
        const double stiff = nu2 + gam * (mu * c / 6.0 + mu * mu * s * c / 4.0);
        const double fth = 1.0 / 8.0 + mu * s / 3.0 + mu * mu * s * s / 4.0;
        const double fl = -(1.0 / 6.0 + mu * s / 4.0);
        for (int i = 0; i < 3; i++) {
            for (int j = 0; j < 3; j++) {
                A[i][j] += w * test[i] * (ddphi[j] + damp * dphi[j] + stiff * phi[j]);
                Bth[i][j] += w * test[i] * gam * fth * phi[j];
            }
            Bl[i] += w * test[i] * gam * fl;
        }
        for (int j = 0; j < 3; j++) {
            cth[j] += w * phi[j] * (1.0 / 3.0 + mu * s + mu * mu * s * s);
            cb[j] += w * (-(0.5 + mu * s) * mu * c * phi[j] - (1.0 / 3.0 + mu * s / 2.0) * dphi[j]);
        }
    }
    /* flapping per unit control and per unit inflow */
    double dbdth[3][3], dbdl[3];
    for (int j = 0; j < 3; j++) {
        double A2[3][3], b[3];
        memcpy(A2, A, sizeof(A2));
        for (int i = 0; i < 3; i++) b[i] = Bth[i][j];
        if (solve3(A2, b)) b[0] = b[1] = b[2] = 0.0;
        for (int i = 0; i < 3; i++) dbdth[i][j] = b[i];
    }
    {
        double A2[3][3], b[3];
        memcpy(A2, A, sizeof(A2));
        for (int i = 0; i < 3; i++) b[i] = Bl[i];
        if (solve3(A2, b)) b[0] = b[1] = b[2] = 0.0;
        for (int i = 0; i < 3; i++) dbdl[i] = b[i];
    }
    /* thrust per unit control (flapping included) and per unit inflow */
    double gth[3], gl = cl;
    for (int j = 0; j < 3; j++) {
        gth[j] = cth[j];
        for (int i = 0; i < 3; i++) gth[j] += cb[i] * dbdth[i][j];
    }
    for (int i = 0; i < 3; i++) gl += cb[i] * dbdl[i];
    for (int j = 0; j < 3; j++) gth[j] *= 0.5 * a;
    gl *= 0.5 * a;
    /* inflow feedback: lambda = mu tan(alpha) + CT / (2 sqrt(mu^2 + lambda^2)) */
    const double ct = fmax(r->lastCTsigma, 0.0) * r->sigma;
    const double lam = inflow_momentum(ct, mu, in->shaftAngle);
    const double V = fmax(sqrt(mu * mu + lam * lam), 1e-3);
    const double dldct = (p->rho > 0.0) ? 1.0 / (2.0 * V * (1.0 + ct * lam / (2.0 * V * V * V)))
                                         : 0.0;
    /* CTs = gth theta + gl lambda(sigma CTs)  ->  dCTs/dtheta = gth / (1 - gl sigma dl/dCT) */
    const double fb = 1.0 - gl * r->sigma * dldct;
    for (int j = 0; j < 3; j++) {
        const double dct = gth[j] / fb;
        const double dl = dldct * r->sigma * dct;
        J[0][j] = dct;
        J[1][j] = dbdth[1][j] + dbdl[1] * dl;
        J[2][j] = dbdth[2][j] + dbdl[2] * dl;
    }
}

/* Stall guard.  The rigid-blade Jacobian has a thrust slope that never changes sign, so past
 * blade stall (C81 tables) a thrust deficit drives the collective up while the thrust falls,
 * without end.  The change of CT/sigma between two updates, less what the cyclic changes
 * explain (Jacobian), is the collective's own effect: when it is negative for an increase of
 * the collective (> 0.2 deg) twice in a row, the collective is capped where that sequence
 * started. */
#define TRIM_STALL_DTHETA (0.2 * PI / 180.0)
#define TRIM_STALL_STRIKES 2

#define TRIM_STALL_FLAPPING (2.0 * PI / 180.0)

static void trim_stall_guard(Rotor *r, const double J[3][3], double target)
{
    /* only near a cyclic trim: while the flapping is large (start-up), the retreating blade's
     * stall comes and goes with the cyclic, not with the collective */
    const int nearCyclicTrim =
        fabs(r->lastB1c) < TRIM_STALL_FLAPPING && fabs(r->lastB1s) < TRIM_STALL_FLAPPING;
    if (r->trimHavePrev && !r->trimCapSet && nearCyclicTrim) {
        const double d0 = r->theta0 - r->trimPrevX[0];
        const double d1 = r->theta1c - r->trimPrevX[1], d2 = r->theta1s - r->trimPrevX[2];
        const double own = (r->lastCTsigma - r->trimPrevCT) - J[0][1] * d1 - J[0][2] * d2;
        /* or: thrust below the target falling beyond the revolution scatter while the
         * collective rises, three updates in a row (the trim walks into stall on a path the
         * rigid Jacobian's cyclic slopes mis-predict, docs/TRIM.md) */
        const double fall = r->lastCTsigma - r->trimPrevCT;
        const int falls = d0 > 0.0 && fall < -2e-4 && r->lastCTsigma < target;
        r->trimFallStrikes = falls ? r->trimFallStrikes + 1 : 0;
        if (r->trimFallStrikes == 1) r->trimFallStart = r->trimPrevX[0];
        if (r->trimFallStrikes >= 3) {
            r->trimCapSet = 1;
            r->trimCap = r->trimFallStart;
        } else if (d0 > TRIM_STALL_DTHETA && own < 0.0) {
            if (r->trimStallStrikes++ == 0) r->trimCapCandidate = r->trimPrevX[0];
            if (r->trimStallStrikes >= TRIM_STALL_STRIKES) {
                r->trimCapSet = 1;
                r->trimCap = r->trimCapCandidate;
            }
        } else {
            r->trimStallStrikes = 0;
        }
    } else if (!nearCyclicTrim) {
        r->trimStallStrikes = 0;
    }
    r->trimPrevX[0] = r->theta0;
    r->trimPrevX[1] = r->theta1c;
    r->trimPrevX[2] = r->theta1s;
    r->trimPrevCT = r->lastCTsigma;
    r->trimHavePrev = 1;
}

/* One Newton step on the controls (relaxed by trim.gain, limited to 3 deg per control), the
 * collective held at or below the stall cap once there is one. */
static void trim_update(Rotor *r, const RotorParams *p, const RotorInputs *in)
{
    double J[3][3];
    trim_jacobian(r, p, in, J);
    memcpy(r->trimJ, J, sizeof(J));
    trim_stall_guard(r, J, p->trimTargetCTsigma);
    double dx[3] = {-(r->lastCTsigma - p->trimTargetCTsigma), -r->lastB1c, -r->lastB1s};
    if (solve3(J, dx)) return;
    const double lim = 3.0 * PI / 180.0;
    double big = 0.0;
    for (int i = 0; i < 3; i++) big = fmax(big, fabs(dx[i]));
    const double scale = p->trimGain * (big > lim ? lim / big : 1.0);
    if (!r->trimCapSet && r->theta0 + scale * dx[0] > p->trimMaxCollective) {
        r->trimCapSet = 1; /* the bound of trim.maxCollective: the same treatment */
        r->trimCap = p->trimMaxCollective;
    }
    if (r->trimCapSet && r->theta0 + scale * dx[0] > r->trimCap) {
        /* the thrust target is beyond what the rotor gives below the cap: the controls are
         * held (back at the cap if the last step passed it), trim.stalled says so and the
         * model warns; the rigid-blade Jacobian cannot steer the cyclic in deep stall */
        r->theta0 = fmin(r->theta0, r->trimCap);
        r->trimStalled = r->lastCTsigma < p->trimTargetCTsigma;
        if (!r->trimStalled) { /* above the target at the cap: only the cyclic moves */
            r->theta1c += scale * dx[1];
            r->theta1s += scale * dx[2];
        }
    } else {
        r->theta0 += scale * dx[0];
        r->theta1c += scale * dx[1];
        r->theta1s += scale * dx[2];
        r->trimStalled = 0;
    }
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
            /* converged: this and the two previous revolutions within the tolerance (a
             * single revolution, or two, can dip below it while the lightly damped lag
             * transient passes through zero: mu = 0.1 went 8.2e-4, 8.1e-4, then 1.3e-3) */
            r->trimConverged = res < p->trimTolerance && r->trimResidual < p->trimTolerance &&
                               r->trimResidualPrev < p->trimTolerance;
            r->trimResidualPrev = r->trimResidual;
            r->trimResidual = res;
            r->revInTrimBlock++;
            if (r->revInTrimBlock >= p->trimRevsPerUpdate) {
                r->revInTrimBlock = 0;
                /* correct down to a quarter of the tolerance, so that the converged state
                 * keeps a margin against the slowly decaying transients */
                if (res >= 0.25 * p->trimTolerance) trim_update(r, p, in);
                /* nearly trimmed: the modes and flap matrices are rebuilt at the trim's
                 * collective (docs/TRIM.md), at most three times */
                if (r->trimConverged) r->trimConvergedOnce = 1;
                /* first when the trim is within 10 % (the big step, early, while the trim still
                 * moves), then within 10 x its tolerance (the small correction) */
                const double near = r->modeRebuilds == 0 ? 0.1 : 10.0 * p->trimTolerance;
                if (p->trimRebuildModes && !r->trimConvergedOnce && res < near &&
                    fabs(r->theta0 - r->modesTheta0) > MODES_RETUNE && r->modeRebuilds < 3 &&
                    r->nm > 0)
                    r->rebuildPending = 1;
            }
        }
    }
}

