/*
 * rotor.c -- assembled rotor: modal blades + flap hinge DOFs + actuator,
 * aerodynamics, inflow, trim, hub loads.  See rotor.h and docs/ROTOR.md.
 *
 * Per blade the unknowns are z = (q_1..q_nm, delta_f).  The equations
 *     M z'' + D z' + K z = F0 + f(t, z, z', z'')
 * have constant M, D, K (modal blade at the initialization collective plus
 * the flap/actuator coupling of flap_dyn.h integrated over the flap span)
 * and aerodynamic and control-pitch forcing f.  They are integrated with
 * the Newmark average-acceleration rule (trapezoidal: unconditionally
 * stable, conserves the quadratic energy of the linear in-vacuo system to
 * round-off) on a grid fixed in azimuth, with a fixed-point iteration on
 * the state-dependent aerodynamic forcing (solver.scheme = 0); or with the
 * linear part propagated exactly (matrix exponential) and the forcing linear
 * (solver.scheme = 1, the default) or quadratic (2) over the step (docs/ROTOR.md,
 * "The exact structural propagator").
 */
#include "rotor.h"
#include "eigen.h"
#include "rotor_internal.h"

#include <math.h>
#include <stdlib.h>
#include <stdio.h>
#include <string.h>

/* tolerance (in internal steps) within which a communication point is taken as a grid
   point */
#define RF_GRID_SNAP 1e-6

#define PI 3.14159265358979323846

/* ------------------------------------------------------------------ */
/* defaults                                                           */

void rotor_default_params(RotorParams *p)
{
    memset(p, 0, sizeof(*p));
    p->radius = 5.1816;             /* 34 ft diameter (Table 1) */
    p->chord = 0.0492 * 5.1816;     /* 0.0492 R */
    p->omega = 392.0 * 2.0 * PI / 60.0;
    p->twist = -10.0 * PI / 180.0;
    p->precone = 0.0;
    p->rho = 1.225;
    p->soundSpeed = 340.3;
    p->elasticAxis = 0.25;
    p->blade.rootType = ROOT_HINGED;
    p->blade.rootOffset = 0.25908;
    p->blade.flapSpring = 447.245;
    p->blade.lagSpring = 326828.0;
    p->blade.torsionSpring = 22153.5;
    p->blade.lagDamping = 1472.8;
    p->blade.nElements = 10;
    p->blade.nModes = 8;
    p->structuralDamping = 0.01;
    p->flapModel = FLAP_COUPLED;
    p->flapEnabled = 1;
    p->flapMidspan = 0.83;
    p->flapSpan = 0.9144;           /* 36 in (Table 3) */
    p->flapChordRatio = 0.35;
    p->flapOverhang = 0.10;
    p->flapFirstMoment = 0.0;
    p->flapInertia = 1.24e-3;
    p->actuatorStiffness = 81.52 * 1.3558179483314004;  /* ft lb/rad -> N m/rad */
    p->actuatorDamping = 0.005 * 1.3558179483314004;
    p->nStations = 20;
    p->inflowModel = INFLOW_PITT_PETERS;
    p->phMaxHarmonic = 6; /* Peters-He: carries the 4, 5, 6/rev loads of five blades */
    p->phShapes = 3;
    p->tipLoss = 0.97;
    p->wakeTurns = 3.0;
    p->wakeAzimuthStep = 15.0 * PI / 180.0;
    p->wakeCoreRadius = 0.1;
    p->wakeViscosity = 1000.0;
    p->wakeTipStrength = 1.0;
    p->wakeNearAge = 30.0 * PI / 180.0;
    p->wakeFarTurns = 1.0;
    p->wakeDiskProbe = 0;
    p->trimMode = 0;
    p->trimTargetCTsigma = 0.075;
    p->trimGain = 0.5;
    p->trimTolerance = 1e-3;
    p->trimRevsPerUpdate = 1;
    p->trimMaxCollective = 30.0 * PI / 180.0;
    p->trimRebuildModes = 1;
    p->stepsPerRev = 360;
    p->maxIterations = 1;
    p->iterTolerance = 1e-6;
    p->outputLoads = 0;
    p->scheme = RF_SCHEME_EXACT;
    p->nGauges = 0;
    rotor_ua_default_params(p);
}

/* ------------------------------------------------------------------ */
/* checks                                                             */

/* CHECK(): rotor_internal.h */

static int finite_pos(double v) { return isfinite(v) && v > 0.0; }

int rotor_check_params(const RotorParams *p, char *err, size_t errlen)
{
    CHECK(finite_pos(p->radius), "rotor.radius = %g m: must be > 0", p->radius);
    CHECK(finite_pos(p->chord) && p->chord < p->radius,
          "rotor.chord = %g m: allowed range (0, rotor.radius = %g)", p->chord, p->radius);
    CHECK(finite_pos(p->omega), "rotor.omega = %g rad/s: must be > 0", p->omega);
    CHECK(isfinite(p->twist) && fabs(p->twist) <= PI / 2,
          "rotor.twist = %g rad: allowed range [-pi/2, pi/2]", p->twist);
    CHECK(isfinite(p->precone) && fabs(p->precone) <= 0.2,
          "rotor.precone = %g rad: allowed range [-0.2, 0.2]", p->precone);
    CHECK(isfinite(p->rho) && p->rho >= 0.0 && p->rho < 10.0,
          "air.density = %g kg/m3: allowed range [0, 10)", p->rho);
    CHECK(finite_pos(p->soundSpeed), "air.speedOfSound = %g m/s: must be > 0", p->soundSpeed);
    CHECK(isfinite(p->elasticAxis) && p->elasticAxis >= 0.0 && p->elasticAxis <= 1.0,
          "blade.elasticAxis = %g: allowed range [0, 1] (chord fraction from the leading edge)",
          p->elasticAxis);
    CHECK(isfinite(p->structuralDamping) && p->structuralDamping >= 0.0 && p->structuralDamping < 1.0,
          "blade.structuralDamping = %g: allowed range [0, 1)", p->structuralDamping);
    CHECK(p->nStations >= 4 && p->nStations <= RF_MAX_STATIONS,
          "aero.stations = %d: allowed range [4, %d]", p->nStations, RF_MAX_STATIONS);
    CHECK(p->inflowModel >= 1 && p->inflowModel <= 5,
          "inflow.model = %d: allowed values 1 (uniform), 2 (Drees), 3 (Pitt-Peters), "
          "4 (Peters-He), 5 (free vortex wake)",
          p->inflowModel);
    if (p->inflowModel == INFLOW_PETERS_HE && ph_check(p->phMaxHarmonic, p->phShapes, err, errlen))
        return 1;
    if (p->inflowModel == INFLOW_FREE_WAKE && rotor_wake_check(p, err, errlen)) return 1;
    CHECK(isfinite(p->tipLoss) && p->tipLoss > 0.5 && p->tipLoss <= 1.0,
          "aero.tipLoss = %g: allowed range (0.5, 1]", p->tipLoss);
    CHECK(p->flapModel >= 1 && p->flapModel <= 3,
          "flap.model = %d: allowed values 1 (coupled), 2 (prescribed), 3 (hardware in the loop)",
          p->flapModel);
    CHECK(p->stepsPerRev >= 36 && p->stepsPerRev <= 7200,
          "solver.stepsPerRev = %d: allowed range [36, 7200]", p->stepsPerRev);
    CHECK(p->maxIterations >= 1 && p->maxIterations <= 50,
          "solver.maxIterations = %d: allowed range [1, 50]", p->maxIterations);
    CHECK(p->scheme >= RF_SCHEME_NEWMARK && p->scheme <= RF_SCHEME_EXACT2,
          "solver.scheme = %d: allowed values 0 (Newmark average acceleration), 1 (exact "
          "structural propagator, forcing linear over the step) and 2 (the same, forcing "
          "quadratic)", p->scheme);
    CHECK(p->outputLoads == 0 || p->outputLoads == 1,
          "solver.outputLoads = %d: allowed values 0 (the step's last evaluation) and 1 "
          "(re-evaluated at the state reached)", p->outputLoads);
    CHECK(isfinite(p->iterTolerance) && p->iterTolerance >= 0.0,
          "solver.tolerance = %g: must be >= 0", p->iterTolerance);
    CHECK(p->trimMode == 0 || p->trimMode == 1,
          "trim.mode = %d: allowed values 0 (controls as inputs), 1 (wind-tunnel trim)",
          p->trimMode);
    CHECK(isfinite(p->trimTargetCTsigma) && p->trimTargetCTsigma > 0.0 &&
              p->trimTargetCTsigma < 0.2,
          "trim.targetCTsigma = %g: allowed range (0, 0.2)", p->trimTargetCTsigma);
    CHECK(isfinite(p->trimGain) && p->trimGain > 0.0 && p->trimGain <= 1.0,
          "trim.gain = %g: allowed range (0, 1]", p->trimGain);
    CHECK(isfinite(p->trimMaxCollective) && p->trimMaxCollective > 0.0 &&
              p->trimMaxCollective <= 1.0,
          "trim.maxCollective = %g rad: allowed range (0, 1]", p->trimMaxCollective);
    CHECK(p->trimRevsPerUpdate >= 1 && p->trimRevsPerUpdate <= 20,
          "trim.revsPerUpdate = %d: allowed range [1, 20]", p->trimRevsPerUpdate);
    CHECK(isfinite(p->trimTolerance) && p->trimTolerance > 0.0,
          "trim.tolerance = %g: must be > 0", p->trimTolerance);
    if (p->flapEnabled) {
        double e = p->blade.rootOffset / p->radius;
        double half = 0.5 * p->flapSpan / p->radius;
        CHECK(finite_pos(p->flapSpan), "flap.spanLength = %g m: must be > 0", p->flapSpan);
        CHECK(p->blade.rootOffset >= 0.0 && p->blade.rootOffset < p->radius,
              "blade.root.offset = %g m, allowed 0 <= offset < rotor.radius = %g m",
              p->blade.rootOffset, p->radius);
        CHECK(p->flapSpan <= p->radius - p->blade.rootOffset + 1e-12 * p->radius,
              "flap.spanLength = %g m is longer than the blade from blade.root.offset = %g m to "
              "the tip at rotor.radius = %g m: allowed range (0, %g] m",
              p->flapSpan, p->blade.rootOffset, p->radius, p->radius - p->blade.rootOffset);
        CHECK(isfinite(p->flapMidspan) && p->flapMidspan - half >= e - 1e-12 &&
                  p->flapMidspan + half <= 1.0 + 1e-12,
              "flap.midspan = %g (r/R) with flap.spanLength = %g m puts the flap outside the "
              "blade: allowed midspan range [%g, %g]",
              p->flapMidspan, p->flapSpan, e + half, 1.0 - half);
        CHECK(isfinite(p->flapChordRatio) && p->flapChordRatio > 0.0 &&
                  p->flapChordRatio < 1.0 - p->elasticAxis,
              "flap.chordRatio = %g: allowed range (0, %g) (the hinge must lie aft of the "
              "elastic axis)",
              p->flapChordRatio, 1.0 - p->elasticAxis);
        CHECK(isfinite(p->flapOverhang) && p->flapOverhang >= 0.0 &&
                  p->flapOverhang < 1.0 - p->flapChordRatio - p->elasticAxis,
              "flap.overhang = %g: allowed range [0, %g) (fraction of chord ahead of the hinge)",
              p->flapOverhang, 1.0 - p->flapChordRatio - p->elasticAxis);
        CHECK(isfinite(p->flapFirstMoment), "flap.firstMoment = %g kg m: must be finite",
              p->flapFirstMoment);
        CHECK(finite_pos(p->flapInertia), "flap.inertia = %g kg m2: must be > 0",
              p->flapInertia);
        CHECK(isfinite(p->actuatorStiffness) && p->actuatorStiffness >= 0.0,
              "actuator.stiffness = %g N m/rad: must be >= 0", p->actuatorStiffness);
        CHECK(isfinite(p->actuatorDamping) && p->actuatorDamping >= 0.0,
              "actuator.damping = %g N m s/rad: must be >= 0", p->actuatorDamping);
        CHECK(p->flapModel != FLAP_COUPLED || p->actuatorStiffness > 0.0,
              "actuator.stiffness = %g N m/rad: must be > 0 with flap.model = 1 (coupled)",
              p->actuatorStiffness);
    }
    CHECK(p->nGauges >= 0 && p->nGauges <= RF_MAX_GAUGES, "loads.nGauges = %d: allowed [0, %d]",
          p->nGauges, RF_MAX_GAUGES);
    for (int g = 0; g < p->nGauges; g++)
        CHECK(isfinite(p->gaugeRadius[g]) && p->gaugeRadius[g] * p->radius >= p->blade.rootOffset &&
                  p->gaugeRadius[g] < 1.0,
              "loads.gaugeRadius[%d] = %g (r/R): allowed range [%g, 1)", g + 1, p->gaugeRadius[g],
              p->blade.rootOffset / p->radius);
    return 0;
}

/* ------------------------------------------------------------------ */
/* helpers                                                            */

/* theta_c(psi) and its first two time derivatives, from s = sin psi, c = cos psi */
static inline void control_pitch_sc(const Rotor *r, double omega, double s, double c, double *th,
                                    double *thd, double *thdd)
{
    *th = r->theta0 + r->theta1c * c + r->theta1s * s;
    *thd = omega * (-r->theta1c * s + r->theta1s * c);
    *thdd = -omega * omega * (r->theta1c * c + r->theta1s * s);
}

static inline void control_pitch(const Rotor *r, double omega, double psi, double *th,
                                 double *thd, double *thdd)
{
    control_pitch_sc(r, omega, sin(psi), cos(psi), th, thd, thdd);
}


static const int FQ_TO_SH[6] = {SH_U, SH_V, SH_W, SH_V1, SH_W1, SH_PHI};

/* Inputs at time t by extrapolation of the communication-point history
 * (FMI 2 co-simulation holds inputs over a step; canInterpolateInputs is
 * false): value, rate and acceleration of the quadratic through the last
 * three communication points (order 2; linear with two).  The rate is then
 * second-order accurate, which the actuator damper c_a d(delta_a)/dt and the
 * prescribed flap's inertial forcing need. */
static void input_at(const Rotor *r, const double *now, const double *prev, const double *prev2,
                     int i, double t, int order, double *v, double *vd, double *vdd)
{
    double x0 = now[i];
    *v = x0;
    *vd = 0.0;
    *vdd = 0.0;
    if (r->nHist >= 1 && order >= 1) {
        double h1 = r->tNow - r->tPrev;
        if (h1 > 0.0) {
            double d1 = (x0 - prev[i]) / h1;
            if (order >= 2 && r->nHist >= 2) {
                double h2 = r->tPrev - r->tPrev2;
                if (h2 > 0.0) {
                    double d2 = (prev[i] - prev2[i]) / h2;
                    double a = 2.0 * (d1 - d2) / (h1 + h2);
                    /* quadratic through the three points, derivative at tNow */
                    double slope = d1 + 0.5 * a * h1;
                    double dt = t - r->tNow;
                    *v = x0 + slope * dt + 0.5 * a * dt * dt;
                    *vd = slope + a * dt;
                    *vdd = a;
                    return;
                }
            }
            double dt = t - r->tNow;
            *v = x0 + d1 * dt;
            *vd = d1;
        }
    }
}

/* ------------------------------------------------------------------ */
/* aerodynamic and pitch forcing of one blade                         */



/* the elastic-axis kinematics a section's aerodynamics needs, in one pass over the modes */
typedef struct {
    double u, vd, v1, wd, wdd, w1, phi, phid, phidd, v1d, w1d;
} SectionKin;

/* also the slope rates v1d, w1d the foreshortening's Coriolis terms need (one pass for both) */
static inline void section_kin(const BladeShape *sh, const double *z, const double *zd,
                               const double *zdd, int nm, SectionKin *k)
{
    double u = 0, vd = 0, v1 = 0, wd = 0, wdd = 0, w1 = 0, ph = 0, phd = 0, phdd = 0;
    double v1d = 0, w1d = 0;
    for (int m = 0; m < nm; m++) {
        const double *q = sh->q[m];
        u += q[SH_U] * z[m];
        v1 += q[SH_V1] * z[m];
        w1 += q[SH_W1] * z[m];
        ph += q[SH_PHI] * z[m];
        vd += q[SH_V] * zd[m];
        wd += q[SH_W] * zd[m];
        phd += q[SH_PHI] * zd[m];
        v1d += q[SH_V1] * zd[m];
        w1d += q[SH_W1] * zd[m];
        wdd += q[SH_W] * zdd[m];
        phdd += q[SH_PHI] * zdd[m];
    }
    k->u = u; k->vd = vd; k->v1 = v1; k->wd = wd; k->wdd = wdd; k->w1 = w1;
    k->phi = ph; k->phid = phd; k->phidd = phdd; k->v1d = v1d; k->w1d = w1d;
}

/* components of Rotor.stPairQ */
enum { PQ_U = 0, PQ_V, PQ_V1, PQ_W, PQ_W1, PQ_PHI };
static const int PQ_SH[6] = {SH_U, SH_V, SH_V1, SH_W, SH_W1, SH_PHI};

/* Two stations at a time: GCC/Clang vector extensions (two doubles, SSE2 on x86-64), plain
 * arrays otherwise; the same IEEE operations lane by lane, so both give the same bits. */
#if defined(__GNUC__)
typedef double RfPair __attribute__((vector_size(16)));
/* unaligned: the table's offset in the model struct is only 8-byte aligned */
static inline RfPair pair_load(const double *p)
{
    RfPair v;
    memcpy(&v, p, sizeof v);
    return v;
}
#define PAIR_LOAD(p) pair_load(p)
#define PAIR_SET(a, b) ((RfPair){(a), (b)})
#define PAIR_LANE(v, j) ((v)[j])
#endif

/* section_kin of every station, two stations at a time from Rotor.stPairQ (the sums of one
 * station are those of section_kin, in the same order) */
static void station_kin(const Rotor *r, int n, const double *z, const double *zd,
                        const double *zdd, SectionKin *kin)
{
    const int nm = r->nm;
    for (int sp = 0; 2 * sp < n; sp++) {
        double o[11][2];
#if defined(__GNUC__)
        RfPair u = {0, 0}, vd = u, v1 = u, wd = u, wdd = u, w1 = u, ph = u, phd = u, phdd = u;
        RfPair v1d = u, w1d = u;
        for (int m = 0; m < nm; m++) {
            const double(*q)[2] = r->stPairQ[sp][m];
            const RfPair a = PAIR_SET(z[m], z[m]), ad = PAIR_SET(zd[m], zd[m]);
            const RfPair add = PAIR_SET(zdd[m], zdd[m]);
            const RfPair qU = PAIR_LOAD(q[PQ_U]), qV = PAIR_LOAD(q[PQ_V]);
            const RfPair qV1 = PAIR_LOAD(q[PQ_V1]), qW = PAIR_LOAD(q[PQ_W]);
            const RfPair qW1 = PAIR_LOAD(q[PQ_W1]), qP = PAIR_LOAD(q[PQ_PHI]);
            u += qU * a;
            v1 += qV1 * a;
            w1 += qW1 * a;
            ph += qP * a;
            vd += qV * ad;
            wd += qW * ad;
            phd += qP * ad;
            v1d += qV1 * ad;
            w1d += qW1 * ad;
            wdd += qW * add;
            phdd += qP * add;
        }
        const RfPair all[11] = {u, vd, v1, wd, wdd, w1, ph, phd, phdd, v1d, w1d};
        for (int c = 0; c < 11; c++) {
            o[c][0] = PAIR_LANE(all[c], 0);
            o[c][1] = PAIR_LANE(all[c], 1);
        }
#else
        memset(o, 0, sizeof o);
        for (int m = 0; m < nm; m++) {
            const double(*q)[2] = r->stPairQ[sp][m];
            for (int j = 0; j < 2; j++) {
                o[0][j] += q[PQ_U][j] * z[m];
                o[2][j] += q[PQ_V1][j] * z[m];
                o[5][j] += q[PQ_W1][j] * z[m];
                o[6][j] += q[PQ_PHI][j] * z[m];
                o[1][j] += q[PQ_V][j] * zd[m];
                o[3][j] += q[PQ_W][j] * zd[m];
                o[7][j] += q[PQ_PHI][j] * zd[m];
                o[9][j] += q[PQ_V1][j] * zd[m];
                o[10][j] += q[PQ_W1][j] * zd[m];
                o[4][j] += q[PQ_W][j] * zdd[m];
                o[8][j] += q[PQ_PHI][j] * zdd[m];
            }
        }
#endif
        for (int j = 0; j < 2 && 2 * sp + j < n; j++) {
            SectionKin *k = &kin[2 * sp + j];
            k->u = o[0][j]; k->vd = o[1][j]; k->v1 = o[2][j]; k->wd = o[3][j];
            k->wdd = o[4][j]; k->w1 = o[5][j]; k->phi = o[6][j]; k->phid = o[7][j];
            k->phidd = o[8][j]; k->v1d = o[9][j]; k->w1d = o[10][j];
        }
    }
}

/* The modal sums the loads need at every station (compute_outputs), two stations at a time:
 * ks[s][0][c] = sum_m q[m][c] z[m], [1]: zd, [2]: zdd, for c = U, V, W, V', W', PHI of z and
 * zdd and U, V, V', W' of zd (the other entries are left as they are) */
static void station_sums(const Rotor *r, int n, const double *z, const double *zd,
                         const double *zdd, double ks[][3][SH_N])
{
    const int nm = r->nm;
    static const int ZC[6] = {PQ_U, PQ_V, PQ_W, PQ_V1, PQ_W1, PQ_PHI};
    static const int DC[4] = {PQ_U, PQ_V, PQ_V1, PQ_W1};
    for (int sp = 0; 2 * sp < n; sp++) {
        double a[6][2], ad[4][2], add[6][2];
#if defined(__GNUC__)
        /* z and zd, then zdd: 10 and 6 accumulators, which stay in the 16 SSE registers */
        RfPair va[6], vad[4], vadd[6];
        for (int c = 0; c < 6; c++) va[c] = vadd[c] = PAIR_SET(0.0, 0.0);
        for (int c = 0; c < 4; c++) vad[c] = PAIR_SET(0.0, 0.0);
        for (int m = 0; m < nm; m++) {
            const double(*q)[2] = r->stPairQ[sp][m];
            const RfPair x = PAIR_SET(z[m], z[m]), xd = PAIR_SET(zd[m], zd[m]);
            for (int c = 0; c < 6; c++) va[c] += PAIR_LOAD(q[ZC[c]]) * x;
            for (int c = 0; c < 4; c++) vad[c] += PAIR_LOAD(q[DC[c]]) * xd;
        }
        for (int m = 0; m < nm; m++) {
            const double(*q)[2] = r->stPairQ[sp][m];
            const RfPair xdd = PAIR_SET(zdd[m], zdd[m]);
            for (int c = 0; c < 6; c++) vadd[c] += PAIR_LOAD(q[ZC[c]]) * xdd;
        }
        for (int j = 0; j < 2; j++) {
            for (int c = 0; c < 6; c++) {
                a[c][j] = PAIR_LANE(va[c], j);
                add[c][j] = PAIR_LANE(vadd[c], j);
            }
            for (int c = 0; c < 4; c++) ad[c][j] = PAIR_LANE(vad[c], j);
        }
#else
        memset(a, 0, sizeof a);
        memset(ad, 0, sizeof ad);
        memset(add, 0, sizeof add);
        for (int m = 0; m < nm; m++) {
            const double(*q)[2] = r->stPairQ[sp][m];
            for (int j = 0; j < 2; j++) {
                for (int c = 0; c < 6; c++) {
                    a[c][j] += q[ZC[c]][j] * z[m];
                    add[c][j] += q[ZC[c]][j] * zdd[m];
                }
                for (int c = 0; c < 4; c++) ad[c][j] += q[DC[c]][j] * zd[m];
            }
        }
#endif
        for (int j = 0; j < 2 && 2 * sp + j < n; j++) {
            double(*k)[SH_N] = ks[2 * sp + j];
            for (int c = 0; c < 6; c++) {
                k[0][PQ_SH[ZC[c]]] = a[c][j];
                k[2][PQ_SH[ZC[c]]] = add[c][j];
            }
            for (int c = 0; c < 4; c++) k[1][PQ_SH[DC[c]]] = ad[c][j];
        }
    }
}

/* f[m] += sum over the stations of the coefficients times the shapes (blade_forcing); the
 * coefficient arrays hold RF_MAX_STATIONS + 1 entries, the one past the last station 0 */
static void station_project(const Rotor *r, int n, const double *cW, const double *cV,
                            const double *cP, const double *cV1, const double *cW1, double *f)
{
    const int nm = r->nm;
    for (int m = 0; m < nm; m++) {
        double acc0 = 0.0, acc1 = 0.0;
#if defined(__GNUC__)
        RfPair acc = {0, 0};
        for (int sp = 0; 2 * sp < n; sp++) {
            const double(*q)[2] = r->stPairQ[sp][m];
            const int s0 = 2 * sp;
            acc += PAIR_SET(cW[s0], cW[s0 + 1]) * PAIR_LOAD(q[PQ_W]) +
                   PAIR_SET(cV[s0], cV[s0 + 1]) * PAIR_LOAD(q[PQ_V]) +
                   PAIR_SET(cP[s0], cP[s0 + 1]) * PAIR_LOAD(q[PQ_PHI]) +
                   PAIR_SET(cV1[s0], cV1[s0 + 1]) * PAIR_LOAD(q[PQ_V1]) +
                   PAIR_SET(cW1[s0], cW1[s0 + 1]) * PAIR_LOAD(q[PQ_W1]);
        }
        acc0 = PAIR_LANE(acc, 0);
        acc1 = PAIR_LANE(acc, 1);
#else
        for (int sp = 0; 2 * sp < n; sp++) {
            const double(*q)[2] = r->stPairQ[sp][m];
            double *acc[2] = {&acc0, &acc1};
            for (int j = 0; j < 2; j++) {
                const int s = 2 * sp + j;
                *acc[j] += cW[s] * q[PQ_W][j] + cV[s] * q[PQ_V][j] + cP[s] * q[PQ_PHI][j] +
                           cV1[s] * q[PQ_V1][j] + cW1[s] * q[PQ_W1][j];
            }
        }
#endif
        f[m] += acc0 + acc1;
    }
}

/* Air velocities and section motion at radius x (see docs/ROTOR.md) into ss from the
 * section's kinematics kn; rho, sound speed and the flap fields of ss are left as they are.
 * The plunge velocity is carried by UP only: eq. 21's C_hh (-w') U_t has the coefficient of
 * C_ha (-U_t U_p), so hDot = 0. */
static inline void section_state_kin(const RotorParams *p, const SectionKin *k, double x,
                                     double builtInPitch, double lam, double sinp, double cosp,
                                     double VR, double th, double thd, double thdd,
                                     SectionState *ss)
{
    const double Om = p->omega, R = p->radius;
    const SectionKin kn = *k;
    ss->UT = Om * (x + kn.u) + VR * sinp + kn.vd + kn.v1 * VR * cosp;
    ss->UP = lam * Om * R + kn.wd + (kn.w1 + p->precone) * VR * cosp;
    ss->UR = VR * cosp;
    ss->theta = th + builtInPitch + kn.phi;
    ss->thetaDot = thd + kn.phid;
    ss->thetaDDot = thdd + kn.phidd;
    ss->hDot = 0.0;
    ss->hDDot = kn.wdd;
}

/* the same at a point of shape sh (the flap points) */
static void section_state(const Rotor *r, const RotorParams *p, const BladeShape *sh, double x,
                          double builtInPitch, const double *z, const double *zd,
                          const double *zdd, double lam, double sinp, double cosp, double VR,
                          double th, double thd, double thdd, SectionState *ss)
{
    SectionKin kn;
    section_kin(sh, z, zd, zdd, r->nm, &kn);
    section_state_kin(p, &kn, x, builtInPitch, lam, sinp, cosp, VR, th, thd, thdd, ss);
}

/* Inflow ratio at aerodynamic point idx (RF_AERO_POINTS index) of blade b at radius x: the
 * linear distribution of inflow_at() without its sin/cos (the azimuth's are known), or the
 * distributed models' value. */
static inline double point_inflow(const Rotor *r, const RotorParams *p, int b, int idx, double x,
                                  double sinp, double cosp)
{
    if (p->inflowModel >= INFLOW_PETERS_HE) return r->lamDist[b][idx];
    return r->inflow.lambda0 +
           (x / p->radius) * (r->inflow.lambdaC * cosp + r->inflow.lambdaS * sinp);
}

/* bound circulation of a section from its lift coefficient (Kutta-Joukowski, L = rho U Gamma) */
static inline double section_gamma(const SectionState *ss, double chord, double cl)
{
    return 0.5 * chord * sqrt(ss->UT * ss->UT + ss->UP * ss->UP) * cl;
}

/* Coriolis coupling through the foreshortening (moderate deflection; docs/ROTOR.md).  The
 * bending slopes pull the blade in by u_f(x) = -1/2 int_e^x (v'^2 + w'^2), whose rate gives
 * the lag force -2 m Omega u_f' (the flap-lag Coriolis force 2 m Omega x beta beta' of a
 * rigid blade); its reaction is the Coriolis part of the tension,
 * dT(x) = int_x^R 2 m Omega v' dxi, acting on the slopes: -dT (w' dw' + v' dv').  The pair
 * does no work (discretely too: the midpoint sums cancel term by term), so the Jacobi integral
 * stays conserved.  Adds the station coefficients of the generalized forces on the shapes
 * V, W' and V' (blade_forcing projects them on the modes) from the stations' kinematics. */
static void coriolis_foreshortening(const Rotor *r, const RotorParams *p, const SectionKin *kin,
                                    double *cV, double *cW1, double *cV1)
{
    const int n = p->nStations;
    const double Om = p->omega;
    double c[RF_MAX_STATIONS], d[RF_MAX_STATIONS];
    for (int s = 0; s < n; s++) {
        const SectionKin *k = &kin[s];
        d[s] = (k->v1 * k->v1d + k->w1 * k->w1d) * r->stW[s];     /* -du_f'/dx dx over the segment */
        c[s] = 2.0 * r->stProps[s].mass * Om * k->vd * r->stW[s]; /* radial Coriolis force */
    }
    double below = 0.0, above = 0.0;
    for (int s = 0; s < n; s++) above += c[s];
    for (int s = 0; s < n; s++) {
        above -= c[s];
        const double ufd = -(below + 0.5 * d[s]);     /* u_f' at the station */
        const double dT = above + 0.5 * c[s];         /* Coriolis tension at the station */
        below += d[s];
        cV[s] += -2.0 * r->stProps[s].mass * Om * ufd * r->stW[s];
        cW1[s] += -dT * kin[s].w1 * r->stW[s];
        cV1[s] += -dT * kin[s].v1 * r->stW[s];
    }
}

/* Generalized forces f (size nz) on blade b at azimuth psi from aerodynamics
 * and from the control-pitch acceleration.  uaDt, uaCommit: the unsteady aerodynamics'
 * step and where its advanced states go (rotor_ua_section; unused at aero.unsteady = 0). */
/* one aerodynamic point's entries of the step's BladeAeroSums (normal force, circulation,
 * velocities) and the first clamped section, for the stations and the flap points alike */
static inline void sums_point(BladeAeroSums *sums, int j, double Fz, double gam,
                              const SectionState *ss, const SectionLoads *sl, double rR,
                              double delta)
{
    sums->Fz[j] = Fz;
    sums->gamma[j] = gam;
    sums->UT[j] = ss->UT;
    sums->UP[j] = ss->UP;
    if (sl->clamped && sums->clamped++ == 0) {
        sums->clampR = rR;
        sums->clampMach = sl->mach;
        sums->clampAlpha = sl->alpha;
        sums->clampDelta = delta;
    }
}

/* a point's weighted share of the blade's thrust, roll and pitch moments and torque */
static inline void sums_rotor(BladeAeroSums *sums, double w, double Fz, double Fy, double x,
                              double sinp, double cosp)
{
    sums->thrust += w * Fz;
    sums->rollM += w * Fz * x * sinp;
    sums->pitchM -= w * Fz * x * cosp;
    sums->torque -= w * Fy * x;
}

static void blade_forcing(const Rotor *r, const RotorParams *p, const RotorInputs *in, int b,
                          double psi, const double *z, const double *zd, const double *zdd,
                          double *f, BladeAeroSums *sums, BladeAirLoads *dist, double uaDt,
                          UaPoint *uaCommit)
{
    const int nm = r->nm, nz = r->nz;
    const double Om = p->omega, R = p->radius;
    const double mu = in->advanceRatio;
    const double sinp = sin(psi), cosp = cos(psi);
    double th, thd, thdd;
    control_pitch_sc(r, Om, sinp, cosp, &th, &thd, &thdd);
    for (int k = 0; k < nz; k++) f[k] = 0.0;
    memset(sums, 0, offsetof(BladeAeroSums, Fz)); /* the scalars; the per-point arrays below */
    if (p->rho <= 0.0 || !p->flapEnabled)
        for (int g = 0; g < RF_FLAP_POINTS; g++) {
            sums->Fz[RF_MAX_STATIONS + g] = sums->gamma[RF_MAX_STATIONS + g] = 0.0;
            sums->UT[RF_MAX_STATIONS + g] = sums->UP[RF_MAX_STATIONS + g] = 0.0;
        }
    if (p->rho <= 0.0)
        for (int s = 0; s < p->nStations; s++) sums->Fz[s] = sums->gamma[s] = sums->UT[s] = sums->UP[s] = 0.0;

    /* every station's kinematics in one pass over the modes; the station forces are gathered
     * as coefficients on the shapes W, V, PHI, V', W' and projected on the modes once */
    const int n = p->nStations;
    SectionKin kin[RF_MAX_STATIONS];
    /* one entry past the stations: 0, the partner of an odd last station (station_project) */
    double cW[RF_MAX_STATIONS + 1], cV[RF_MAX_STATIONS + 1], cP[RF_MAX_STATIONS + 1];
    double cV1[RF_MAX_STATIONS + 1], cW1[RF_MAX_STATIONS + 1];
    station_kin(r, n, z, zd, zdd, kin);
    for (int s = 0; s <= n; s++) cW[s] = cV[s] = cP[s] = cV1[s] = cW1[s] = 0.0;

    /* inertial forcing of the rigid control-pitch acceleration (blade torsion
     * and e_g coupling at the stations; the flap through phiThetaCoupling) */
    const double cth = cos(th), sth = sin(th); /* of the control pitch */
    if (thdd != 0.0) {
        for (int s = 0; s < n; s++) {
            const SectionProps *sp = &r->stProps[s];
            double w = r->stW[s];
            /* cos, sin of th + stTheta by the sum formulas (the station's from the table) */
            const double cx = cth * r->stCosTheta[s] - sth * r->stSinTheta[s];
            const double sx = sth * r->stCosTheta[s] + cth * r->stSinTheta[s];
            cP[s] += -sp->I_polar * thdd * w;
            cW[s] += -sp->mass * sp->cg_offset * cx * thdd * w;
            cV[s] += sp->mass * sp->cg_offset * sx * thdd * w;
        }
        if (nz > nm) f[nm] += -r->phiThetaCoupling * thdd;
    }

    if (nm > 0) coriolis_foreshortening(r, p, kin, cV, cW1, cV1);

    const double VR = mu * Om * R;
    SectionState ss;
    SectionLoads sl;
    if (p->rho > 0.0) {
        memset(&ss, 0, sizeof(ss));
        ss.rho = p->rho;
        ss.soundSpeed = p->soundSpeed;
        for (int s = 0; s < n; s++) {
            const double x = r->stX[s];
            const double lam = point_inflow(r, p, b, s, x, sinp, cosp);
            section_state_kin(p, &kin[s], x, r->stTheta[s], lam, sinp, cosp, VR, th, thd, thdd, &ss);
            /* cos, sin of the section pitch th + twist + phi: the sum formulas with the
             * twist's from the table and the small elastic twist's from its series */
            double cph, sph;
            airfoil_sincos_small(kin[s].phi, &sph, &cph);
            const double cx = cth * r->stCosTheta[s] - sth * r->stSinTheta[s];
            const double sx = sth * r->stCosTheta[s] + cth * r->stSinTheta[s];
            airfoil_section_loads_cs(&r->airfoil, &r->geom, &ss, cx * cph - sx * sph,
                                     sx * cph + cx * sph, &sl);
            if (p->unsteady) rotor_ua_section(r, p, b, s, 0, &ss, uaDt, uaCommit, &sl);
            double Fz = sl.Fz, Fy = sl.Fy, Mx = sl.Mx;
            double gam = section_gamma(&ss, p->chord, sl.cl);
            if (x > p->tipLoss * R) { /* tip loss: no lift outboard of B R (a segment boundary), drag kept */
                Fz = 0.0;
                Mx = 0.0;
                gam = 0.0;
            }
            sums_point(sums, s, Fz, gam, &ss, &sl, x / R, 0.0);
            const double w = r->stW[s];
            cW[s] += w * Fz;
            cV[s] += w * Fy;
            cP[s] += w * Mx;
            sums_rotor(sums, w, Fz, Fy, x, sinp, cosp);
            if (dist) {
                dist->Fz[s] = Fz;
                dist->Fy[s] = Fy;
                dist->Mx[s] = Mx;
            }
        }
    }
    station_project(r, n, cW, cV, cP, cV1, cW1, f);
    if (p->rho <= 0.0) {
        if (dist) memset(dist, 0, sizeof *dist);
        return;
    }
    /* flap increments (Theodorsen quasi-steady or table) at the flap Gauss points */
    if (p->flapEnabled) {
        double delta = z[nm], deltad = zd[nm], deltadd = zdd[nm];
        for (int g = 0; g < RF_FLAP_POINTS; g++) {
            const BladeShape *sh = &r->fpShape[g];
            const double x = r->fpX[g];
            SectionLoads base, withf;
            section_state(r, p, sh, x, r->fpTheta[g], z, zd, zdd,
                          point_inflow(r, p, b, RF_MAX_STATIONS + g, x, sinp, cosp), sinp, cosp,
                          VR, th, thd, thdd, &ss);
            if (!p->unsteady && r->airfoil.model != AIRFOIL_C81) {
                /* analytic quasi-steady section: the increment directly (one evaluation) */
                ss.delta = delta;
                ss.deltaDot = deltad;
                ss.deltaDDot = deltadd;
                base = (SectionLoads){0};
                airfoil_flap_increment(&r->airfoil, &r->geomFlap, &ss, cos(ss.theta), sin(ss.theta),
                                       &withf);
            } else {
                ss.delta = 0.0;
                ss.deltaDot = 0.0;
                ss.deltaDDot = 0.0;
                airfoil_section_loads(&r->airfoil, &r->geom, &ss, &base);
                if (p->unsteady) rotor_ua_section(r, p, b, RF_AERO_POINTS + g, 0, &ss, uaDt, uaCommit, &base);
                ss.delta = delta;
                ss.deltaDot = deltad;
                ss.deltaDDot = deltadd;
                airfoil_section_loads(&r->airfoil, &r->geomFlap, &ss, &withf);
                if (p->unsteady) rotor_ua_section(r, p, b, RF_MAX_STATIONS + g, 1, &ss, uaDt, uaCommit, &withf);
            }
            double dFz = withf.Fz - base.Fz, dFy = withf.Fy - base.Fy, dMx = withf.Mx - base.Mx;
            sums_point(sums, RF_MAX_STATIONS + g, dFz, section_gamma(&ss, p->chord, withf.cl - base.cl),
                       &ss, &withf, x / R, delta);
            const double w = r->fpW[g];
            for (int k = 0; k < nm; k++)
                f[k] += w * (dFz * sh->q[k][SH_W] + dFy * sh->q[k][SH_V] + dMx * sh->q[k][SH_PHI]);
            sums->hinge += w * withf.H;
            sums_rotor(sums, w, dFz, dFy, x, sinp, cosp);
            if (dist) {
                dist->fpFz[g] = dFz;
                dist->fpMx[g] = dMx;
            }
        }
        if (nz > nm) f[nm] += sums->hinge;
    }
    if (dist) {
        dist->hinge = sums->hinge;
        dist->thrust = sums->thrust;
        dist->torque = sums->torque;
    }
}

/* ------------------------------------------------------------------ */
/* initialization                                                     */

static void gauss4(double a, double b, double *x, double *w)
{
    static const double xi[4] = {-0.8611363115940526, -0.3399810435848563, 0.3399810435848563,
                                 0.8611363115940526};
    static const double wi[4] = {0.3478548451374538, 0.6521451548625461, 0.6521451548625461,
                                 0.3478548451374538};
    for (int i = 0; i < 4; i++) {
        x[i] = 0.5 * (a + b) + 0.5 * (b - a) * xi[i];
        w[i] = 0.5 * (b - a) * wi[i];
    }
}

static int build_effective(Rotor *r, double h, double *A, int *piv, int n)
{
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++)
            A[i * n + j] = r->M[i][j] + 0.5 * h * r->D[i][j] + 0.25 * h * h * r->K[i][j];
    return lu_factor(n, A, piv);
}

/* the forcing of the ns solved DOFs in the blade's current state, M z'' + D z' + K z (what
 * its accelerations were solved with) */
static void blade_forcing_now(const Rotor *r, const BladeState *bs, int ns, double *u)
{
    for (int i = 0; i < ns; i++) {
        double acc = 0.0;
        for (int j = 0; j < ns; j++)
            acc += r->M[i][j] * bs->zdd[j] + r->D[i][j] * bs->zd[j] + r->K[i][j] * bs->z[j];
        u[i] = acc;
    }
}

/* solver.scheme = 1: the exact propagator of M z'' + D z' + K z = u(t) over a step h with u
 * linear over it (first-order hold), from the exponential of the augmented matrix
 *     C = [[0, I, 0, 0], [-M^-1 K, -M^-1 D, M^-1, 0], [0, 0, 0, I], [0, 0, 0, 0]]
 * for (z, z', v, g), v' = g, g' = 0 (Van Loan): exp(C h) = [[Phi, Ga, Gb], [0, I, h I], [0, 0, I]],
 * so y1 = Phi y0 + Ga u0 + Gb (u1 - u0) / h.  The linear structure then has no phase or
 * amplitude error at any frequency (the Newmark rule shifts a mode at w by (w h)^2 / 12, which
 * the near-resonant blade modes amplify in the N/rev hub loads); what is left is the forcing's
 * interpolation, O(h^2) without that amplification. */
static int build_propagator(Rotor *r, double h, int ns)
{
    const int n2 = 2 * ns, N = 5 * ns;
    double Mlu[(RF_MAX_MODES + 1) * (RF_MAX_MODES + 1)];
    int piv[RF_MAX_MODES + 1];
    for (int i = 0; i < ns; i++)
        for (int j = 0; j < ns; j++) Mlu[i * ns + j] = r->M[i][j];
    if (lu_factor(ns, Mlu, piv)) return 1;
    double *C = calloc((size_t)2 * N * N, sizeof *C);
    if (!C) return 1;
    double *E = C + (size_t)N * N;
    double col[RF_MAX_MODES + 1];
    for (int j = 0; j < ns; j++) {
        C[j * N + ns + j] = h;                /* z' */
        C[(n2 + j) * N + 3 * ns + j] = h;      /* v' = g */
        C[(3 * ns + j) * N + 4 * ns + j] = 2.0 * h; /* g' = 2 k */
        for (int blk = 0; blk < 3; blk++) {  /* columns of M^-1 K, M^-1 D, M^-1 */
            for (int i = 0; i < ns; i++)
                col[i] = blk == 0 ? r->K[i][j] : blk == 1 ? r->D[i][j] : (i == j ? 1.0 : 0.0);
            lu_solve(ns, Mlu, piv, col);
            const double sg = blk == 2 ? h : -h;
            for (int i = 0; i < ns; i++) {
                C[(ns + i) * N + blk * ns + j] = sg * col[i];
                /* column-major: column j of M^-1 [K D] and of M^-1 */
                if (blk < 2) r->expMKD[(blk * ns + j) * ns + i] = col[i];
                else r->expMinv[j * ns + i] = col[i];
            }
        }
    }
    int rc = mat_expm(N, C, E);
    /* column-major, columns of 2 ns: Phi, G0 - G1 and G1 (linear: v0 = u0, g0 = (u1 - u0)/h),
     * Q0, Qm, Q1 (quadratic through u(-h), u0, u1: g0 = (u1 - u(-h)) / 2h, k0 = (u1 - 2 u0 +
     * u(-h)) / 2h^2) */
    if (!rc)
        for (int i = 0; i < n2; i++) {
            for (int j = 0; j < n2; j++) r->expPhi[j * n2 + i] = E[i * N + j];
            for (int j = 0; j < ns; j++) {
                const double ga = E[i * N + n2 + j], gb = E[i * N + 3 * ns + j];
                const double gc = E[i * N + 4 * ns + j];
                r->expG0[j * n2 + i] = ga - gb / h;
                r->expG1[j * n2 + i] = gb / h;
                r->expQ0[j * n2 + i] = ga - gc / (h * h);
                r->expQm[j * n2 + i] = -gb / (2.0 * h) + gc / (2.0 * h * h);
                r->expQ1[j * n2 + i] = gb / (2.0 * h) + gc / (2.0 * h * h);
            }
        }
    free(C);
    return rc;
}

/* solver.scheme = 1: the end of the exact step for the forcing u at it, (z, z') = yB + G1 u,
 * and (zdd not NULL) its accelerations z'' = M^-1 u - M^-1 [K D] (z, z') (column-major axpy
 * loops) */
static void exact_end(const Rotor *restrict r, const double *restrict G1, int ns,
                      const double *restrict yB, const double *restrict u, double *restrict z,
                      double *restrict zd, double *restrict zdd)
{
    const int n2 = 2 * ns;
    double y[2 * (RF_MAX_MODES + 1)];
    for (int i = 0; i < n2; i++) y[i] = yB[i];
    for (int j = 0; j < ns; j++) {
        const double *g = G1 + j * n2, a = u[j];
        for (int i = 0; i < n2; i++) y[i] += g[i] * a;
    }
    for (int i = 0; i < ns; i++) {
        z[i] = y[i];
        zd[i] = y[ns + i];
    }
    if (!zdd) return;
    for (int i = 0; i < ns; i++) zdd[i] = 0.0;
    for (int j = 0; j < ns; j++) {
        const double *m = r->expMinv + j * ns, a = u[j];
        for (int i = 0; i < ns; i++) zdd[i] += m[i] * a;
    }
    for (int j = 0; j < n2; j++) {
        const double *m = r->expMKD + j * ns, a = y[j];
        for (int i = 0; i < ns; i++) zdd[i] -= m[i] * a;
    }
}

/* number of DOFs integrated (the flap DOF only in the coupled model) */
static int n_solve(const Rotor *r, const RotorParams *p)
{
    return (p->flapEnabled && p->flapModel == FLAP_COUPLED) ? r->nz : r->nm;
}

static void compute_outputs(const Rotor *r, const RotorParams *p, const RotorInputs *in,
                            RotorOutputs *out, unsigned groups);

/* Stations: midpoints of equal segments from the root offset to B R and from B R to the tip
 * (B = aero.tipLoss), so the tip-loss cut at B R is a segment boundary wherever the stations
 * fall and the lift integral converges with the station count (docs/ROTOR.md).  x: radii,
 * w: segment lengths, m.  Also rotor_state.c's check of a deserialized state. */
int rotor_station_layout(const RotorParams *p, double *x, double *w, char *err, size_t errlen)
{
    const double R = p->radius, e = p->blade.rootOffset, xB = p->tipLoss * R;
    if (xB <= e) {
        snprintf(err, errlen, "aero.tipLoss = %g: B R = %g m must lie outboard of the blade root "
                 "(blade.root.offset = %g m): allowed range (%g, 1]", p->tipLoss, xB, e, e / R);
        return 1;
    }
    int nOut = 0;
    if (xB < R) {
        nOut = (int)lround(p->nStations * (R - xB) / (R - e));
        if (nOut < 1) nOut = 1;
        if (nOut > p->nStations - 2) nOut = p->nStations - 2;
    }
    const int nIn = p->nStations - nOut;
    for (int s = 0; s < p->nStations; s++) {
        const double dx = s < nIn ? (xB - e) / nIn : (R - xB) / nOut;
        x[s] = s < nIn ? e + (s + 0.5) * dx : xB + (s - nIn + 0.5) * dx;
        w[s] = dx;
    }
    return 0;
}

/* Everything derived from the modes at the collective theta0: the rotating modes (flap-lag
 * coupling of the pitched sections), their shapes at the stations, flap points, tip, gauges
 * and the exported points, the modal and flap-coupling matrices (the flap section matrices at
 * the pitch theta0 + twist) and the Newmark effective matrix.  rotor_init, and
 * rotor_rebuild_modes once the trim has nearly settled. */
static int build_structure(Rotor *r, const RotorParams *p, double theta0, char *err,
                           size_t errlen)
{
    BladeConfig cfg = p->blade;
    cfg.radius = p->radius;
    cfg.omega = p->omega;
    cfg.theta0 = theta0;
    cfg.twistLinear = p->twist;
    cfg.precone = p->precone;
    /* blade.nModes = 0: rigid blade (no elastic DOF; the modes are still computed for the
     * calculated parameters) -- the limit case of the single-DOF flap closed form */
    const int rigid = (cfg.nModes == 0);
    if (rigid) cfg.nModes = 1;
    if (blade_modal_analysis(&r->props, &cfg, &r->modal, err, errlen)) return 1;
    const double R = p->radius, e = cfg.rootOffset;
    r->nm = rigid ? 0 : r->modal.nModes;
    r->nz = r->nm + (p->flapEnabled ? 1 : 0);
    r->modesTheta0 = theta0;
    for (int s = 0; s < p->nStations; s++) blade_shape_at(&r->modal, r->stX[s], &r->stShape[s]);
    memset(r->stPairQ, 0, sizeof r->stPairQ); /* an odd station count: the last pair's second is 0 */
    for (int s = 0; s < p->nStations; s++)
        for (int k = 0; k < RF_MAX_MODES; k++)
            for (int c = 0; c < 6; c++) r->stPairQ[s / 2][k][c][s % 2] = r->stShape[s].q[k][PQ_SH[c]];
    blade_shape_at(&r->modal, R, &r->tipShape);
    for (int g = 0; g < p->nGauges; g++)
        blade_shape_at(&r->modal, p->gaugeRadius[g] * R, &r->gaugeShape[g]);
    for (int j = 0; j < RF_SHAPE_POINTS; j++) {
        BladeShape sh;
        double x = e + (R - e) * j / (RF_SHAPE_POINTS - 1);
        r->shapeR[j] = x / R;
        blade_shape_at(&r->modal, x, &sh);
        for (int k = 0; k < RF_MAX_MODES; k++) {
            r->shapeW[k][j] = k < r->modal.nModes ? sh.q[k][SH_W] : 0.0;
            r->shapeV[k][j] = k < r->modal.nModes ? sh.q[k][SH_V] : 0.0;
            r->shapePhi[k][j] = k < r->modal.nModes ? sh.q[k][SH_PHI] : 0.0;
        }
    }

    /* modal blade matrices */
    memset(r->M, 0, sizeof(r->M));
    memset(r->D, 0, sizeof(r->D));
    memset(r->K, 0, sizeof(r->K));
    memset(r->F0, 0, sizeof(r->F0));
    for (int i = 0; i < r->nm; i++) {
        r->M[i][i] = 1.0;
        r->K[i][i] = r->modal.freq[i] * fabs(r->modal.freq[i]); /* keeps a divergent mode's sign */
        r->F0[i] = r->modal.f0[i];
        for (int j = 0; j < r->nm; j++) r->D[i][j] = r->modal.C[i][j] + r->modal.G[i][j];
        r->D[i][i] += 2.0 * p->structuralDamping * fabs(r->modal.freq[i]);
    }

    /* flap coupling: integrate the section matrices over the flap span */
    r->phiThetaCoupling = 0.0;
    r->hingeD = (1.0 - p->flapChordRatio - p->elasticAxis) * p->chord;
    if (p->flapEnabled) {
        const int nm = r->nm, nz = r->nz;
        double x0 = p->flapMidspan * R - 0.5 * p->flapSpan, x1 = x0 + p->flapSpan;
        gauss4(x0, x1, r->fpX, r->fpW);
        const double sf = p->flapFirstMoment / p->flapSpan, jf = p->flapInertia / p->flapSpan;
        for (int g = 0; g < RF_FLAP_POINTS; g++) {
            SectionProps sp;
            FlapSectionMatrices fm;
            double T[FQ_N][RF_MAX_MODES + 1];
            double x = r->fpX[g];
            blade_shape_at(&r->modal, x, &r->fpShape[g]);
            blade_props_at(&r->props, x, &sp);
            r->fpTheta[g] = p->twist * (x - e) / (R - e) + sp.twist;
            double theta = theta0 + r->fpTheta[g];
            flap_section_matrices(x, theta, p->precone, r->hingeD, sf, jf, p->omega, &fm);
            memset(T, 0, sizeof(T));
            for (int i = 0; i < 6; i++)
                for (int k = 0; k < nm; k++) T[i][k] = r->fpShape[g].q[k][FQ_TO_SH[i]];
            T[FQ_D][nm] = 1.0;
            const double w = r->fpW[g];
            for (int a = 0; a < nz; a++) {
                for (int c = 0; c < nz; c++) {
                    double sm = 0.0, sg = 0.0, sk = 0.0;
                    for (int i = 0; i < FQ_N; i++)
                        for (int j = 0; j < FQ_N; j++) {
                            double tt = T[i][a] * T[j][c];
                            if (tt == 0.0) continue;
                            sm += tt * fm.M[i][j];
                            sg += tt * (fm.G[i][j] - fm.G[j][i]);
                            sk += tt * fm.K[i][j];
                        }
                    r->M[a][c] += w * sm;
                    r->D[a][c] += w * sg;
                    r->K[a][c] += w * sk;
                }
                double sfv = 0.0;
                for (int i = 0; i < FQ_N; i++) sfv += T[i][a] * fm.F[i];
                r->F0[a] += w * sfv;
            }
            /* rigid pitch acceleration acts on the flap like phi'' (same coefficient) */
            r->phiThetaCoupling += w * fm.M[FQ_D][FQ_PHI];
        }
        if (p->flapModel == FLAP_COUPLED) {
            r->K[nm][nm] += p->actuatorStiffness;
            r->D[nm][nm] += p->actuatorDamping;
        }
    }

    /* time integration set-up */
    r->hNominal = 2.0 * PI / (p->omega * p->stepsPerRev);
    const int ns = n_solve(r, p);
    if (build_effective(r, r->hNominal, r->Aeff, r->piv, ns)) {
        snprintf(err, errlen, "singular structural system (check blade.nModes and flap inputs)");
        return 1;
    }
    if (p->scheme >= RF_SCHEME_EXACT && build_propagator(r, r->hNominal, ns)) {
        snprintf(err, errlen, "solver.scheme = 1: no exact structural propagator (singular mass "
                 "matrix or non-finite exponential; check blade.nModes and flap inputs)");
        return 1;
    }

    return 0;
}

/* Mass-weighted projection of nodal vectors: out = Phi_new^T M (Phi_old q) for the FE mass M
 * (assembled element by element, blade_element_matrices), i.e. the coordinates in the new
 * mass-normalized modes of the deflection the old modes describe (exact when the new modes
 * span it). */
static int project_modes(const BladeProps *props, const BladeModal *mo, const BladeModal *mn,
                         int nm, const double *q, double *out, char *err, size_t errlen)
{
    const int nd = 9 * mo->nElements + 6;
    double *u = calloc((size_t)nd, sizeof(double)), *mu = calloc((size_t)nd, sizeof(double));
    double *Ke = calloc(225, sizeof(double)), *Me = calloc(225, sizeof(double));
    double *Ge = calloc(225, sizeof(double)), *fe = calloc(15, sizeof(double));
    int rc = (!u || !mu || !Ke || !Me || !Ge || !fe);
    if (rc) snprintf(err, errlen, "modes at the trimmed collective: out of memory");
    for (int k = 0; !rc && k < nm; k++)
        for (int i = 0; i < nd; i++) u[i] += mo->phi[k][i] * q[k];
    for (int el = 0; !rc && el < mo->nElements; el++) {
        if (blade_element_matrices(props, &mn->cfg, el, Ke, Me, Ge, fe, err, errlen)) {
            rc = 1;
            break;
        }
        for (int a = 0; a < 15; a++)
            for (int b = 0; b < 15; b++) mu[9 * el + a] += Me[15 * a + b] * u[9 * el + b];
    }
    for (int j = 0; !rc && j < nm; j++) {
        double v = 0.0;
        for (int i = 0; i < nd; i++) v += mn->phi[j][i] * mu[i];
        out[j] = v;
    }
    free(u);
    free(mu);
    free(Ke);
    free(Me);
    free(Ge);
    free(fe);
    return rc;
}

int rotor_rebuild_modes(Rotor *r, const RotorParams *p, double theta0, char *err, size_t errlen)
{
    const int nm = r->nm;
    BladeModal *old = calloc(1, sizeof(BladeModal));
    if (!old) {
        snprintf(err, errlen, "modes at the trimmed collective: out of memory");
        return 1;
    }
    *old = r->modal;
    if (build_structure(r, p, theta0, err, errlen)) {
        free(old);
        return 1;
    }
    int rc = 0;
    for (int b = 0; b < RF_NB && !rc && nm > 0; b++) {
        BladeState *bs = &r->b[b];
        double *v[4] = {bs->z, bs->zd, bs->zdd, bs->zddPrev};
        for (int k = 0; k < 4 && !rc; k++) {
            double q[RF_MAX_MODES];
            rc = project_modes(&r->props, old, &r->modal, nm, v[k], q, err, errlen);
            for (int i = 0; i < nm && !rc; i++) v[k][i] = q[i];
        }
    }
    free(old);
    /* the exact scheme's forcing history is not a state to project: restarted from the
     * forcing of the projected state (no extrapolation in the next step's predictor) */
    if (!rc && p->scheme >= RF_SCHEME_EXACT)
        for (int b = 0; b < RF_NB; b++) { /* and hPrev = 0: the next step's forcing linear */
            blade_forcing_now(r, &r->b[b], n_solve(r, p), r->b[b].u);
            memcpy(r->b[b].uPrev, r->b[b].u, sizeof r->b[b].u);
            r->b[b].hPrev = 0.0;
        }
    r->modeRebuilds++;
    return rc;
}

int rotor_init(Rotor *r, const RotorParams *p, const RotorInputs *in, double startTime,
               char *err, size_t errlen)
{
    if (rotor_check_params(p, err, errlen)) return 1;
    /* props and airfoil are loaded by the caller into r->props / r->airfoil */
    BladeConfig cfg = p->blade;
    cfg.radius = p->radius;
    cfg.omega = p->omega;
    r->theta0 = in->collective;
    r->theta1c = in->lateralCyclic;
    r->theta1s = in->longitudinalCyclic;
    if (p->trimMode == 1 && in->collective == 0.0 && p->rho > 0.0) {
        /* start the trim from blade-element/momentum: theta_.75 = 6 CT/(sigma a) + 1.5 lambda */
        double sig = RF_NB * p->chord / (PI * p->radius);
        double a = (r->airfoil.model == AIRFOIL_ANALYTIC) ? r->airfoil.liftSlope : 5.73;
        double lam = inflow_momentum(p->trimTargetCTsigma * sig, in->advanceRatio, in->shaftAngle);
        double e0 = p->blade.rootOffset;
        double th75 = 6.0 * p->trimTargetCTsigma / a + 1.5 * lam;
        r->theta0 = th75 - p->twist * (0.75 * p->radius - e0) / (p->radius - e0);
    }
    const double R = p->radius, e = cfg.rootOffset;
    r->sigma = RF_NB * p->chord / (PI * R);

    /* section geometry */
    memset(&r->geom, 0, sizeof(r->geom));
    r->geom.chord = p->chord;
    r->geom.elasticAxis = 2.0 * p->elasticAxis - 1.0;
    r->geom.hasFlap = 0;
    r->geomFlap = r->geom;
    if (p->flapEnabled) {
        r->geomFlap.hasFlap = 1;
        r->geomFlap.flapChordRatio = p->flapChordRatio;
        r->geomFlap.overhang = p->flapOverhang;
        if (airfoil_section_init(&r->geomFlap, err, errlen)) return 1;
    }
    if (airfoil_section_init(&r->geom, err, errlen)) return 1;
    if (rotor_ua_init(r, p, err, errlen)) return 1;

    /* stations (the modes' shapes there: build_structure).  Their inertia is the segment's
     * (the table integrated exactly over it: mass, mass x cg offset, polar inertia), not the
     * midpoint's: the table's steps (flap section, tip weight) would otherwise move the blade's
     * mass moments by a few percent with the station count (docs/ROTOR.md); the pitch is the
     * aerodynamic point's. */
    if (rotor_station_layout(p, r->stX, r->stW, err, errlen)) return 1;
    for (int s = 0; s < p->nStations; s++) {
        SectionProps sp;
        const double x = r->stX[s];
        blade_props_at(&r->props, x, &sp);
        blade_props_average(&r->props, x - 0.5 * r->stW[s], x + 0.5 * r->stW[s], &r->stProps[s]);
        r->stTheta[s] = p->twist * (x - e) / (R - e) + sp.twist;
        r->stCosTheta[s] = cos(r->stTheta[s]);
        r->stSinTheta[s] = sin(r->stTheta[s]);
    }
    /* modes, shapes, matrices at the initial collective (the trim start); the trim rebuilds
     * them at its collective once it has nearly converged (rotor_rebuild_modes) */
    r->modeRebuilds = 0;
    r->rebuildPending = 0;
    r->trimConvergedOnce = 0;
    if (build_structure(r, p, r->theta0, err, errlen)) return 1;
    const int ns = n_solve(r, p);

    r->t0 = startTime;
    r->time = startTime;
    r->stepIndex = 0;
    r->nHist = 0;
    r->tNow = startTime;
    for (int i = 0; i < RF_NB; i++) {
        r->uNow[i] = in->actuatorInput[i];
        r->dNow[i] = in->flapInput[i];
    }

    /* initial inflow: momentum at the target or a nominal thrust */
    {
        double ct0 = (p->trimMode == 1 ? p->trimTargetCTsigma : 0.07) * r->sigma;
        if (p->rho <= 0.0) ct0 = 0.0;
        r->ctFiltered = ct0;
        r->clFiltered = 0.0;
        r->cmFiltered = 0.0;
        double ad = in->shaftAngle;
        if (p->inflowModel == INFLOW_DREES)
            inflow_drees(ct0, in->advanceRatio, ad, &r->inflow);
        else {
            r->inflow.lambda0 = inflow_momentum(ct0, in->advanceRatio, ad);
            r->inflow.lambdaC = 0.0;
            r->inflow.lambdaS = 0.0;
        }
        if (p->inflowModel == INFLOW_PETERS_HE) rotor_ph_start(r, p, in, ct0);
    }

    /* initial state: static equilibrium under the steady forcing */
    {
        const int n = ns;
        double A[(RF_MAX_MODES + 1) * (RF_MAX_MODES + 1)];
        int piv[RF_MAX_MODES + 1];
        double rhs[RF_MAX_MODES + 1];
        for (int i = 0; i < n; i++)
            for (int j = 0; j < n; j++) A[i * n + j] = r->K[i][j];
        for (int i = 0; i < n; i++) rhs[i] = r->F0[i];
        if (n > r->nm) rhs[r->nm] += p->actuatorStiffness * in->actuatorInput[0];
        if (lu_factor(n, A, piv)) {
            snprintf(err, errlen, "singular static stiffness (a free rigid-body mode: give the "
                                  "hinged root a spring or use a rotating blade)");
            return 1;
        }
        for (int b = 0; b < RF_NB; b++) {
            BladeState *bs = &r->b[b];
            memset(bs, 0, sizeof(*bs));
            double x[RF_MAX_MODES + 1];
            for (int i = 0; i < n; i++) rhs[i] = r->F0[i];
            if (n > r->nm) rhs[r->nm] += p->actuatorStiffness * in->actuatorInput[b];
            if (p->flapEnabled && n == r->nm)
                for (int i = 0; i < n; i++) rhs[i] -= r->K[i][r->nm] * in->flapInput[b];
            memcpy(x, rhs, sizeof(double) * n);
            lu_solve(n, A, piv, x);
            for (int i = 0; i < n; i++) bs->z[i] = x[i];
            if (p->flapEnabled && p->flapModel != FLAP_COUPLED) bs->z[r->nm] = in->flapInput[b];
        }
    }
    /* free-response perturbations, then accelerations consistent with the state */
    for (int b = 0; b < RF_NB; b++) {
        BladeState *bs = &r->b[b];
        for (int k = 0; k < r->nm; k++) bs->z[k] += p->initialModal[k];
        if (ns > r->nm) bs->z[r->nm] += p->initialFlap;
    }
    if (p->inflowModel == INFLOW_FREE_WAKE) rotor_wake_init(r, p, in);
    {
        double A[(RF_MAX_MODES + 1) * (RF_MAX_MODES + 1)];
        int piv[RF_MAX_MODES + 1];
        for (int i = 0; i < ns; i++)
            for (int j = 0; j < ns; j++) A[i * ns + j] = r->M[i][j];
        if (lu_factor(ns, A, piv)) {
            snprintf(err, errlen, "singular mass matrix (flap.inertia too small?)");
            return 1;
        }
        double sumT = 0.0, sumL = 0.0, sumM = 0.0; /* the rotor's air loads at the start */
        for (int b = 0; b < RF_NB; b++) {
            BladeState *bs = &r->b[b];
            double f[RF_MAX_MODES + 1], rhs[RF_MAX_MODES + 1];
            BladeAeroSums sums;
            double psi = 2.0 * PI * b / RF_NB;
            if (p->unsteady) /* indicial states at rest at the initial state */
                blade_forcing(r, p, in, b, psi, bs->z, bs->zd, bs->zdd, f, &sums, NULL, -1.0, r->ua[b]);
            blade_forcing(r, p, in, b, psi, bs->z, bs->zd, bs->zdd, f, &sums, &r->airLoads[b], 0.0,
                          NULL);
            for (int i = 0; i < ns; i++) {
                double acc = r->F0[i] + f[i];
                for (int j = 0; j < ns; j++) acc -= r->D[i][j] * bs->zd[j] + r->K[i][j] * bs->z[j];
                if (ns == r->nm && r->nz > r->nm) acc -= r->K[i][r->nm] * bs->z[r->nm];
                rhs[i] = acc;
            }
            if (ns > r->nm) rhs[r->nm] += p->actuatorStiffness * in->actuatorInput[b];
            lu_solve(ns, A, piv, rhs);
            for (int i = 0; i < ns; i++) bs->zdd[i] = rhs[i];
            if (p->scheme >= RF_SCHEME_EXACT) { /* the forcing these accelerations solve */
                blade_forcing_now(r, bs, ns, bs->u);
                memcpy(bs->uPrev, bs->u, sizeof bs->u);
            }
            sumT += sums.thrust;
            sumL += sums.rollM;
            sumM += sums.pitchM;
        }
        /* solver.scheme = 1, Pitt-Peters: the Heun update's first rates from the loads at the
         * start (not the nominal thrust of the initial inflow, an O(h) error in the first step
         * that the transient would carry) */
        if (p->scheme >= RF_SCHEME_EXACT && p->inflowModel == INFLOW_PITT_PETERS && p->rho > 0.0) {
            const double R = p->radius, q = p->rho * PI * R * R * (p->omega * R) * (p->omega * R);
            r->ctFiltered = sumT / q;
            r->clFiltered = sumL / (q * R);
            r->cmFiltered = sumM / (q * R);
        }
    }
    r->revIndex = 0;
    r->revAccCT = r->revAccB1c = r->revAccB1s = r->revAccN = 0.0;
    r->revInTrimBlock = 0;
    r->trimConverged = 0;
    r->trimIterations = 0;
    r->trimHavePrev = r->trimStallStrikes = r->trimCapSet = r->trimStalled = r->trimFallStrikes = 0;
    r->trimCap = r->trimCapCandidate = r->trimPrevCT = r->trimFallStart = 0.0;
    r->trimResidual = 1.0;
    r->trimResidualPrev = 1.0;
    r->clampCount = 0;
    return 0;
}

/* ------------------------------------------------------------------ */
/* one internal step of size h ending at t1                            */

typedef struct {
    BladeAeroSums sums[RF_NB];
} StepSums;

static int blade_advance(Rotor *r, const RotorParams *p, const RotorInputs *in, int b, double t1,
                         double h, const double *Aeff, const int *piv, int exact,
                         BladeAeroSums *sumsOut)
{
    const int nm = r->nm, nz = r->nz;
    const int ns = n_solve(r, p);
    BladeState *bs = &r->b[b];
    const double psi = p->omega * (t1 - r->t0) + 2.0 * PI * b / RF_NB;
    double z1[RF_MAX_MODES + 1], zd1[RF_MAX_MODES + 1], zdd1[RF_MAX_MODES + 1];
    double zp[RF_MAX_MODES + 1], zdp[RF_MAX_MODES + 1];
    double f[RF_MAX_MODES + 1], rhs[RF_MAX_MODES + 1];
    BladeAeroSums sums;

    /* prescribed flap motion (prescribed or hardware-in-the-loop) */
    double dP = 0.0, dPd = 0.0, dPdd = 0.0;
    double ua = 0.0, uad = 0.0, uadd = 0.0;
    if (p->flapEnabled) {
        if (p->flapModel == FLAP_COUPLED)
            input_at(r, r->uNow, r->uPrev, r->uPrev2, b, t1, 2, &ua, &uad, &uadd);
        else
            input_at(r, r->dNow, r->dPrev, r->dPrev2, b, t1, 2, &dP, &dPd, &dPdd);
    }
    /* predictor parts */
    for (int i = 0; i < nz; i++) {
        zp[i] = bs->z[i] + h * bs->zd[i] + 0.25 * h * h * bs->zdd[i];
        zdp[i] = bs->zd[i] + 0.5 * h * bs->zdd[i];
        /* predictor: accelerations extrapolated linearly from the last two steps, so the
         * fixed-point iteration starts O(h^2) from its answer.  The ratio is capped at 1: after
         * a tiny partial step (a communication point a few ns off the grid, e.g. libcosim's
         * integer-ns clock) h / hPrev ~ 1e6 would amplify the round-off of that step's
         * acceleration into a divergent guess. */
        const double ratio = bs->hPrev > 0.0 ? fmin(h / bs->hPrev, 1.0) : 0.0;
        zdd1[i] = bs->zdd[i] + ratio * (bs->zdd[i] - bs->zddPrev[i]);
    }
    if (nz > nm && ns == nm) {
        zdd1[nm] = dPdd;
    }
    /* solver.scheme = 1: the free part of the exact step, yB = Phi y0 + (G0 - G1) u0, with u0
     * the forcing the accelerations at t0 were solved with (BladeState.u); the first trial is
     * the exact step with the forcing extrapolated linearly from the last two steps (ratio
     * capped as for the accelerations) and the accelerations extrapolated as above */
    double yB[2 * (RF_MAX_MODES + 1)], zE[RF_MAX_MODES + 1], zdE[RF_MAX_MODES + 1];
    double u1E[RF_MAX_MODES + 1];
    const double *G1 = r->expG1;
    int quad = 0;
    if (exact) {
        const int n2 = 2 * ns;
        double u1[RF_MAX_MODES + 1];
        /* solver.scheme = 2 and the last step a full one: the forcing quadratic through
         * u(-h), u0, u1; otherwise (and in scheme 1) linear through u0, u1 */
        quad = p->scheme == RF_SCHEME_EXACT2 && fabs(bs->hPrev - h) <= 1e-9 * h;
        G1 = quad ? r->expQ1 : r->expG1;
        const double *G0 = quad ? r->expQ0 : r->expG0;
        for (int i = 0; i < n2; i++) yB[i] = 0.0;
        for (int j = 0; j < ns; j++) {
            const double a = bs->z[j], ad = bs->zd[j], u = bs->u[j], um = bs->uPrev[j];
            const double *c = r->expPhi + j * n2, *cd = r->expPhi + (ns + j) * n2;
            const double *g = G0 + j * n2, *gm = r->expQm + j * n2;
            if (quad)
                for (int i = 0; i < n2; i++) yB[i] += c[i] * a + cd[i] * ad + g[i] * u + gm[i] * um;
            else
                for (int i = 0; i < n2; i++) yB[i] += c[i] * a + cd[i] * ad + g[i] * u;
        }
        const double ratio = bs->hPrev > 0.0 ? fmin(h / bs->hPrev, 1.0) : 0.0;
        for (int i = 0; i < ns; i++) u1[i] = bs->u[i] + ratio * (bs->u[i] - bs->uPrev[i]);
        exact_end(r, G1, ns, yB, u1, zE, zdE, NULL); /* z'' of the trial: extrapolated (above) */
    }
    const int iterMax = p->maxIterations; /* vacuum too: the foreshortening Coriolis terms are nonlinear */
    for (int it = 0; it < iterMax; it++) {
        for (int i = 0; i < nz; i++) {
            z1[i] = zp[i] + 0.25 * h * h * zdd1[i];
            zd1[i] = zdp[i] + 0.5 * h * zdd1[i];
        }
        if (exact) /* the trial: the predicted or the last exact step's end state */
            for (int i = 0; i < ns; i++) {
                z1[i] = zE[i];
                zd1[i] = zdE[i];
            }
        if (nz > nm && ns == nm) {
            z1[nm] = dP;
            zd1[nm] = dPd;
            zdd1[nm] = dPdd;
        }
        /* trial: no commit; the loads of the last one are the outputs' (solver.outputLoads) */
        blade_forcing(r, p, in, b, psi, z1, zd1, zdd1, f, &sums, &r->airLoads[b], h, NULL);
        for (int i = 0; i < ns; i++) {
            double acc = r->F0[i] + f[i];
            if (!exact)
                for (int j = 0; j < ns; j++) acc -= r->D[i][j] * zdp[j] + r->K[i][j] * zp[j];
            /* prescribed flap: its motion forces the blade rows */
            if (nz > nm && ns == nm)
                acc -= r->M[i][nm] * dPdd + r->D[i][nm] * dPd + r->K[i][nm] * dP;
            rhs[i] = acc;
        }
        if (ns > nm) rhs[nm] += p->actuatorStiffness * ua + p->actuatorDamping * uad;
        if (exact) { /* rhs = u1: the end state and its accelerations */
            memcpy(u1E, rhs, sizeof(double) * (size_t)ns);
            exact_end(r, G1, ns, yB, u1E, zE, zdE, rhs);
        } else
            lu_solve(ns, Aeff, piv, rhs);
        double change = 0.0, scale = 1e-30;
        for (int i = 0; i < ns; i++) {
            change = fmax(change, fabs(rhs[i] - zdd1[i]));
            scale = fmax(scale, fabs(rhs[i]));
            zdd1[i] = rhs[i];
        }
        if (change <= p->iterTolerance * scale) break;
    }
    for (int i = 0; i < nz; i++) bs->zddPrev[i] = bs->zdd[i];
    if (p->scheme >= RF_SCHEME_EXACT) memcpy(bs->uPrev, bs->u, sizeof bs->u);
    bs->hPrev = h;
    for (int i = 0; i < nz; i++) {
        bs->z[i] = zp[i] + 0.25 * h * h * zdd1[i];
        bs->zd[i] = zdp[i] + 0.5 * h * zdd1[i];
        bs->zdd[i] = zdd1[i];
    }
    if (exact) {
        for (int i = 0; i < ns; i++) {
            bs->z[i] = zE[i];
            bs->zd[i] = zdE[i];
        }
        memcpy(bs->u, u1E, sizeof(double) * (size_t)ns);
    }
    if (nz > nm && ns == nm) {
        bs->z[nm] = dP;
        bs->zd[nm] = dPd;
        bs->zdd[nm] = dPdd;
    }
    if (!exact && p->scheme >= RF_SCHEME_EXACT) blade_forcing_now(r, bs, ns, bs->u); /* partial */
    if (p->unsteady) { /* the indicial states advance once, with the final state of the step */
        BladeAeroSums fin;
        blade_forcing(r, p, in, b, psi, bs->z, bs->zd, bs->zdd, f, &fin, &r->airLoads[b], h, r->ua[b]);
    }
    *sumsOut = sums;
    return 0;
}

int rotor_step(Rotor *r, const RotorParams *p, const RotorInputs *in, double tEnd, char *err,
               size_t errlen)
{
    /* input history (one record per communication point) */
    if (tEnd <= r->time) {
        snprintf(err, errlen, "communication step size %g s: must be > 0", tEnd - r->time);
        return 1;
    }
    for (int i = 0; i < RF_NB; i++) {
        if (!isfinite(in->actuatorInput[i]) || !isfinite(in->flapInput[i])) {
            snprintf(err, errlen, "actuator.input[%d] = %g, flap.deflectionInput[%d] = %g: must be finite",
                     i + 1, in->actuatorInput[i], i + 1, in->flapInput[i]);
            return 1;
        }
    }
    if (r->time > r->tNow) { /* a new communication point: shift the input history */
        r->tPrev2 = r->tPrev;
        r->tPrev = r->tNow;
        memcpy(r->uPrev2, r->uPrev, sizeof(r->uPrev));
        memcpy(r->dPrev2, r->dPrev, sizeof(r->dPrev));
        memcpy(r->uPrev, r->uNow, sizeof(r->uNow));
        memcpy(r->dPrev, r->dNow, sizeof(r->dNow));
        if (r->nHist < 2) r->nHist++;
        r->tNow = r->time;
    }
    memcpy(r->uNow, in->actuatorInput, sizeof(r->uNow));
    memcpy(r->dNow, in->flapInput, sizeof(r->dNow));
    if (p->trimMode == 0) {
        r->theta0 = in->collective;
        r->theta1c = in->lateralCyclic;
        r->theta1s = in->longitudinalCyclic;
    }

    const double hN = r->hNominal;
    const int ns = n_solve(r, p);
    r->stepClamps = 0;
    while (r->time < tEnd - 1e-9 * hN) { /* 1e-12 h is below one ulp once t > 8 s */
        /* next grid point */
        long k1 = r->stepIndex + 1;
        double tGrid = r->t0 + k1 * hN;
        double t1 = tGrid;
        int onGrid = 1;
        double shift = 0.0;
        if (fabs(t1 - tEnd) <= RF_GRID_SNAP * hN) {
            /* a communication point within RF_GRID_SNAP steps of the grid (a master with a
               time resolution, e.g. libcosim's integer nanoseconds) is the grid point: the
               grid is re-anchored there so the mismatch does not accumulate, and the step
               is the grid step */
            shift = tEnd - tGrid;
            r->t0 += shift;
            t1 = tEnd;
        } else if (t1 > tEnd) {
            t1 = tEnd;
            onGrid = 0;
        }
        double h = t1 - r->time - shift;
        const double *A = r->Aeff;
        const int *piv = r->piv;
        double Atmp[(RF_MAX_MODES + 1) * (RF_MAX_MODES + 1)];
        int pivTmp[RF_MAX_MODES + 1];
        /* the exact propagator is built for the nominal step; a partial step is Newmark's.  A
         * grid step's length differs from hN by the round-off of the times it is computed from
         * (about 1 ulp of t: above 1e-12 hN once t > 2 s), so the test is 1e-9 hN, not the
         * 1e-12 hN of the Newmark factorization */
        const int exact = p->scheme >= RF_SCHEME_EXACT && fabs(h - hN) <= 1e-9 * hN;
        if (!exact && fabs(h - hN) > 1e-12 * hN) {
            if (build_effective(r, h, Atmp, pivTmp, ns)) {
                snprintf(err, errlen, "singular effective matrix at step %g s", h);
                return 1;
            }
            A = Atmp;
            piv = pivTmp;
        }
        BladeAeroSums sums[RF_NB];
        rotor_ph_predict(r, p, in, h, p->omega * (t1 - r->t0)); /* Peters-He: lamDist at t1 */
        InflowState inflowStart;
        const int heun = rotor_inflow_predict(r, p, in, h, &inflowStart);
        for (int b = 0; b < RF_NB; b++) blade_advance(r, p, in, b, t1, h, A, piv, exact, &sums[b]);
        for (int b = 0; b < RF_NB; b++) {
            if (sums[b].clamped && r->stepClamps == 0) {
                r->clampBlade = b + 1;
                r->clampR = sums[b].clampR;
                r->clampMach = sums[b].clampMach;
                r->clampAlpha = sums[b].clampAlpha;
                r->clampDelta = sums[b].clampDelta;
            }
            r->stepClamps += sums[b].clamped;
            r->clampCount += sums[b].clamped;
        }
        if (rotor_inflow_update(r, p, in, sums, h, p->omega * (t1 - r->t0),
                                heun ? &inflowStart : NULL, err, errlen))
            return 1;
        rotor_revolution_bookkeeping(r, p, in, sums, p->omega * (t1 - r->t0), h);
        if (r->rebuildPending) {
            r->rebuildPending = 0;
            if (rotor_rebuild_modes(r, p, r->theta0, err, errlen)) return 1;
        }
        r->time = t1;
        if (onGrid) r->stepIndex = k1;
        /* a partial step that ends exactly where tEnd is: time stays off grid */
        /* a flap beyond +-2 pi has diverged even while its numbers are still finite */
        for (int b = 0; b < RF_NB; b++)
            for (int i = 0; i < r->nz; i++)
                if (!isfinite(r->b[b].z[i]) || !isfinite(r->b[b].zd[i]) ||
                    (i == r->nm && fabs(r->b[b].z[i]) > 2.0 * PI)) {
                    snprintf(err, errlen,
                             "the solution diverged at t = %g s (blade %d, DOF %d); reduce the "
                             "step (solver.stepsPerRev) or check the inputs",
                             t1, b + 1, i + 1);
                    return 1;
                }
    }
    rotor_ph_current(r, p, in); /* Peters-He: lamDist at the current time, for the outputs */
    return 0;
}

/* ------------------------------------------------------------------ */
/* loads and outputs                                                  */

/* Foreshortening of the elastic axis (moderate deflection): the radial pull-in of a point at
 * radius x from the bending slopes inboard of it,
 *   u_f(x) = -1/2 int_e^x (v'^2 + w'^2) dxi,
 * and its first and second time derivatives (v' = dv/dx etc., dots: time), by the midpoint
 * rule over the station segments (docs/ROTOR.md, Loads).  uf[s], ufd[s], ufdd[s] at the
 * stations; ufEnd*: at the end of the last segment (the tip). */
typedef struct {
    double uf[RF_MAX_STATIONS], ufd[RF_MAX_STATIONS], ufdd[RF_MAX_STATIONS];
    double v1[RF_MAX_STATIONS], w1[RF_MAX_STATIONS];
} Foreshortening;

/* from the stations' modal sums ks (station_sums) */
static void foreshortening(const Rotor *r, const RotorParams *p, double ks[][3][SH_N],
                           Foreshortening *fs)
{
    double a0 = 0.0, a1 = 0.0, a2 = 0.0; /* integrals up to the start of the segment */
    for (int s = 0; s < p->nStations; s++) {
        const double v1 = ks[s][0][SH_V1], w1 = ks[s][0][SH_W1];
        const double v1d = ks[s][1][SH_V1], w1d = ks[s][1][SH_W1];
        const double v1dd = ks[s][2][SH_V1], w1dd = ks[s][2][SH_W1];
        const double q0 = 0.5 * (v1 * v1 + w1 * w1);
        const double q1 = v1 * v1d + w1 * w1d;
        const double q2 = v1d * v1d + v1 * v1dd + w1d * w1d + w1 * w1dd;
        const double hw = 0.5 * r->stW[s];
        fs->uf[s] = -(a0 + q0 * hw);
        fs->ufd[s] = -(a1 + q1 * hw);
        fs->ufdd[s] = -(a2 + q2 * hw);
        fs->v1[s] = v1;
        fs->w1[s] = w1;
        a0 += q0 * r->stW[s];
        a1 += q1 * r->stW[s];
        a2 += q2 * r->stW[s];
    }
}

/* the first station at or outboard of radius x (nStations: none) */
static int station_at(const Rotor *r, const RotorParams *p, double x)
{
    int s = 0;
    while (s < p->nStations && x > r->stX[s]) s++;
    return s;
}

/* u_f at radius x (linear between the stations, 0 at the root offset); s = station_at(x) */
static double foreshortening_at_s(const Rotor *r, const RotorParams *p,
                                  const Foreshortening *fs, double x, int s)
{
    const double x0 = s > 0 ? r->stX[s - 1] : p->blade.rootOffset;
    const double u0 = s > 0 ? fs->uf[s - 1] : 0.0;
    if (s == p->nStations) return u0;
    return u0 + (fs->uf[s] - u0) * (x - x0) / fmax(r->stX[s] - x0, 1e-12);
}

/* cos, sin of the section pitch th + twist + phi at station s, as in blade_forcing (sum
 * formulas, tables, series): cth0, sth0 those of th */
static inline void station_pitch_cs(const Rotor *r, int s, double cth0, double sth0, double phi,
                                    double *ct, double *st)
{
    double cph, sph;
    airfoil_sincos_small(phi, &sph, &cph);
    const double cx = cth0 * r->stCosTheta[s] - sth0 * r->stSinTheta[s];
    const double sx = sth0 * r->stCosTheta[s] + cth0 * r->stSinTheta[s];
    *ct = cx * cph - sx * sph;
    *st = sx * cph + cx * sph;
}

/* the blade-normal load of station s's segment: inertia (m, cg offset eg, accelerations wdd
 * and thxdd, pitch cosine ct) and air load Fz, times the segment length w */
static inline double station_fz(double m, double eg, double w, double wdd, double ct,
                                double thxdd, double Fz)
{
    double fz = -m * (wdd + eg * ct * thxdd);
    fz *= w;
    fz += w * Fz;
    return fz;
}

/* the same of a flap point (mwd, gwd, kwd: its coupling M[W][D], G[W][D] - G[D][W],
 * K[W][D] of flap_dyn.h; Qd, Qdd, Qv: flap rate, acceleration and deflection; w: its span;
 * Fz: its air load) */
static inline double flap_point_fz(double mwd, double gwd, double kwd, double Qv, double Qd,
                                   double Qdd, double w, double Fz)
{
    const double gl = -(mwd * Qdd + gwd * Qd + kwd * Qv) * w;
    return gl + w * Fz;
}

/* The vertical force of one blade, F[2] of blade_loads with the same operations: only the
 * modal sums it needs (phi, w'' and phi''), two stations at a time */
static double blade_vertical_force(const Rotor *r, const RotorParams *p, const BladeState *bs,
                                   double th, double thdd, const BladeAirLoads *al)
{
    const int nm = r->nm, n = p->nStations;
    const double cth0 = cos(th), sth0 = sin(th);
    double Fz = 0.0;
    for (int sp = 0; 2 * sp < n; sp++) {
        double ph[2], wdd[2], phdd[2];
#if defined(__GNUC__)
        RfPair a = PAIR_SET(0.0, 0.0), b = a, c = a;
        for (int m = 0; m < nm; m++) {
            const double(*q)[2] = r->stPairQ[sp][m];
            const RfPair x = PAIR_SET(bs->z[m], bs->z[m]), xdd = PAIR_SET(bs->zdd[m], bs->zdd[m]);
            a += PAIR_LOAD(q[PQ_PHI]) * x;
            b += PAIR_LOAD(q[PQ_W]) * xdd;
            c += PAIR_LOAD(q[PQ_PHI]) * xdd;
        }
        for (int j = 0; j < 2; j++) {
            ph[j] = PAIR_LANE(a, j);
            wdd[j] = PAIR_LANE(b, j);
            phdd[j] = PAIR_LANE(c, j);
        }
#else
        for (int j = 0; j < 2; j++) {
            ph[j] = wdd[j] = phdd[j] = 0.0;
            for (int m = 0; m < nm; m++) {
                const double(*q)[2] = r->stPairQ[sp][m];
                ph[j] += q[PQ_PHI][j] * bs->z[m];
                wdd[j] += q[PQ_W][j] * bs->zdd[m];
                phdd[j] += q[PQ_PHI][j] * bs->zdd[m];
            }
        }
#endif
        for (int j = 0; j < 2 && 2 * sp + j < n; j++) {
            const int s = 2 * sp + j;
            const SectionProps *sec = &r->stProps[s];
            double ct, st;
            station_pitch_cs(r, s, cth0, sth0, ph[j], &ct, &st);
            Fz += station_fz(sec->mass, sec->cg_offset, r->stW[s], wdd[j], ct, thdd + phdd[j],
                             al->Fz[s]);
        }
    }
    if (!p->flapEnabled) return Fz;
    const double sf = p->flapFirstMoment / p->flapSpan;
    for (int g = 0; g < RF_FLAP_POINTS; g++) {
        double mwd, gwd, kwd;
        flap_vertical_coupling(th + r->fpTheta[g], p->precone, sf, p->omega, &mwd, &gwd, &kwd);
        Fz += flap_point_fz(mwd, gwd, kwd, bs->z[nm], bs->zd[nm], bs->zdd[nm], r->fpW[g],
                            al->fpFz[g]);
    }
    return Fz;
}

/* The force summation over one blade in the rotating frame about the hub centre: the
 * inertial loads of the stations and flap points at the state reached plus the air loads al,
 * into F and Mo; with nG > 0 also the moments about the blade's first nG gauge points (gM,
 * blade 1's outputs).  th, thdd: the blade's control pitch and its second derivative;
 * fpS: station_at of each flap point. */
static void blade_loads(const Rotor *r, const RotorParams *p, const BladeState *bs, double th,
                        double thdd, const BladeAirLoads *al, const int *fpS, int nG,
                        double F[3], double Mo[3], double gM[][3])
{
    const int nm = r->nm;
    const double Om = p->omega, R = p->radius;
    const double cth0 = cos(th), sth0 = sin(th);
    for (int i = 0; i < 3; i++) F[i] = Mo[i] = 0.0;
    double gpos[RF_MAX_GAUGES][3];
    double ks[RF_MAX_STATIONS][3][SH_N];
    station_sums(r, p->nStations, bs->z, bs->zd, bs->zdd, ks);
    Foreshortening fs;
    foreshortening(r, p, ks, &fs);
    for (int g = 0; g < nG; g++) {
        gM[g][0] = gM[g][1] = gM[g][2] = 0.0;
        gpos[g][0] = p->gaugeRadius[g] * R + msum(&r->gaugeShape[g], SH_U, bs->z, nm) +
                     foreshortening_at_s(r, p, &fs, p->gaugeRadius[g] * R,
                                         station_at(r, p, p->gaugeRadius[g] * R));
        gpos[g][1] = msum(&r->gaugeShape[g], SH_V, bs->z, nm);
        gpos[g][2] = msum(&r->gaugeShape[g], SH_W, bs->z, nm);
    }
    for (int s = 0; s < p->nStations; s++) {
        const SectionProps *sp = &r->stProps[s];
        const double x = r->stX[s], w = r->stW[s], m = sp->mass, eg = sp->cg_offset;
        /* axial: elastic stretch of the modes plus the foreshortening from bending */
        const double(*k)[SH_N] = ks[s];
        const double u = k[0][SH_U] + fs.uf[s], v = k[0][SH_V];
        const double ww = k[0][SH_W];
        const double ud = k[1][SH_U] + fs.ufd[s];
        const double vd = k[1][SH_V];
        const double udd = k[2][SH_U] + fs.ufdd[s];
        const double vdd = k[2][SH_V];
        const double wdd = k[2][SH_W];
        const double phi = k[0][SH_PHI], phidd = k[2][SH_PHI];
        const double thxdd = thdd + phidd;
        double ct, st;
        station_pitch_cs(r, s, cth0, sth0, phi, &ct, &st);
        double fx = m * Om * Om * (x + u) + 2.0 * m * Om * vd - m * udd;
        double fy = m * Om * Om * (v + eg * ct) - 2.0 * m * Om * ud - m * (vdd - eg * st * thxdd);
        const double fz = station_fz(m, eg, w, wdd, ct, thxdd, al->Fz[s]);
        double mx = -sp->I_polar * (thxdd + Om * Om * st * ct) - m * eg * ct * wdd;
        fx *= w; fy *= w; mx *= w;
        fy += w * al->Fy[s];
        mx += w * al->Mx[s];
        /* the air loads act on the deflected section: its normal and chordwise axes lean
         * by the slopes, e_z' = e_z - (w' + beta_p) e_x, e_y' = e_y - v' e_x, so lift and
         * drag have a radial component (moderate deflection) */
        fx -= w * ((fs.w1[s] + p->precone) * al->Fz[s] + fs.v1[s] * al->Fy[s]);
        const double pos[3] = {x + u, v, ww};
        F[0] += fx; F[1] += fy; F[2] += fz;
        Mo[0] += pos[1] * fz - pos[2] * fy + mx;
        Mo[1] += pos[2] * fx - pos[0] * fz;
        Mo[2] += pos[0] * fy - pos[1] * fx;
        for (int g = 0; g < nG; g++) {
            if (x <= p->gaugeRadius[g] * R) continue;
            double rr[3] = {pos[0] - gpos[g][0], pos[1] - gpos[g][1], pos[2] - gpos[g][2]};
            gM[g][0] += rr[1] * fz - rr[2] * fy + mx;
            gM[g][1] += rr[2] * fx - rr[0] * fz;
            gM[g][2] += rr[0] * fy - rr[1] * fx;
        }
    }
    /* flap: aerodynamic increments and the inertial coupling loads */
    if (!p->flapEnabled) return;
    const double sf = p->flapFirstMoment / p->flapSpan, jf = p->flapInertia / p->flapSpan;
    for (int g = 0; g < RF_FLAP_POINTS; g++) {
        const BladeShape *sh = &r->fpShape[g];
        const double x = r->fpX[g], w = r->fpW[g];
        FlapSectionMatrices fm;
        flap_section_coupling(x, th + r->fpTheta[g], p->precone, r->hingeD, sf, jf, Om, &fm);
        /* the section's deflections (the loads need no blade rates: every coupling term
         * involves the flap's own motion) */
        double qu = 0.0, qv = 0.0, qw = 0.0, qw1 = 0.0; /* msum's, in one pass */
        for (int m = 0; m < nm; m++) {
            const double *q = sh->q[m];
            qu += q[SH_U] * bs->z[m];
            qv += q[SH_V] * bs->z[m];
            qw += q[SH_W] * bs->z[m];
            qw1 += q[SH_W1] * bs->z[m];
        }
        const double d = bs->z[nm], dd = bs->zd[nm], ddd = bs->zdd[nm];
        /* generalized inertial load on each blade coordinate: -(M Q'' + (G-G^T) Q' + K Q - F),
         * only the delta-involving couplings (rows 0..5, column delta) */
        double gl[6];
        for (int i = 0; i < 6; i++)
            gl[i] = -(fm.M[i][FQ_D] * ddd + (fm.G[i][FQ_D] - fm.G[FQ_D][i]) * dd +
                      fm.K[i][FQ_D] * d) * w;
        double fx = gl[FQ_U] - w * (qw1 + p->precone) * al->fpFz[g];
        double fy = gl[FQ_V];
        const double fz = flap_point_fz(fm.M[FQ_W][FQ_D], fm.G[FQ_W][FQ_D] - fm.G[FQ_D][FQ_W],
                                        fm.K[FQ_W][FQ_D], d, dd, ddd, w, al->fpFz[g]);
        double mx = gl[FQ_PHI] + w * al->fpMx[g];
        double my = -gl[FQ_W1], mz = gl[FQ_V1];
        const double pos[3] = {x + qu + foreshortening_at_s(r, p, &fs, x, fpS[g]), qv, qw};
        F[0] += fx; F[1] += fy; F[2] += fz;
        Mo[0] += pos[1] * fz - pos[2] * fy + mx;
        Mo[1] += pos[2] * fx - pos[0] * fz + my;
        Mo[2] += pos[0] * fy - pos[1] * fx + mz;
        for (int gg = 0; gg < nG; gg++) {
            if (x <= p->gaugeRadius[gg] * R) continue;
            double rr[3] = {pos[0] - gpos[gg][0], pos[1] - gpos[gg][1], pos[2] - gpos[gg][2]};
            gM[gg][0] += rr[1] * fz - rr[2] * fy + mx;
            gM[gg][1] += rr[2] * fx - rr[0] * fz + my;
            gM[gg][2] += rr[0] * fy - rr[1] * fx + mz;
        }
    }
}

/* The output groups in `groups` (RO_*) at the state reached; the other fields of out are left
 * as they are.  One loop over the blades serves every group asked for. */
static void compute_outputs(const Rotor *r, const RotorParams *p, const RotorInputs *in,
                            RotorOutputs *out, unsigned groups)
{
    const int nm = r->nm;
    const double Om = p->omega, R = p->radius;
    const double psi0 = Om * (r->time - r->t0);
    const int hub = (groups & RO_HUB) != 0, one = (groups & RO_BLADE1) != 0;
    const int vert = (groups & RO_HUB_VERTICAL) && !hub; /* hub.force[3] alone */
    const int flap = (groups & RO_FLAP) && p->flapEnabled, energy = (groups & RO_ENERGY) != 0;
    const int status = (groups & RO_STATUS) != 0;
    if (hub) {
        memset(out->hubForce, 0, sizeof(out->hubForce));
        memset(out->hubMoment, 0, sizeof(out->hubMoment));
    }
    if (vert) out->hubForce[2] = 0.0;
    if (one) {
        out->tipFlap = out->tipLag = out->tipTwist = 0.0;
        memset(out->gaugeFlapMoment, 0, sizeof(out->gaugeFlapMoment));
        memset(out->gaugeChordMoment, 0, sizeof(out->gaugeChordMoment));
        memset(out->gaugeTorsionMoment, 0, sizeof(out->gaugeTorsionMoment));
        memset(out->stationInflow, 0, sizeof(out->stationInflow));
        memset(out->stationNormalForce, 0, sizeof(out->stationNormalForce));
    }
    if (groups & RO_FLAP) {
        memset(out->flapDeflection, 0, sizeof(out->flapDeflection));
        memset(out->flapRate, 0, sizeof(out->flapRate));
        memset(out->hingeMoment, 0, sizeof(out->hingeMoment));
        memset(out->actuatorPower, 0, sizeof(out->actuatorPower));
        memset(out->actuatorMoment, 0, sizeof(out->actuatorMoment));
        memset(out->hingeStiffness, 0, sizeof(out->hingeStiffness));
        memset(out->hingeDamping, 0, sizeof(out->hingeDamping));
    }
    double jac = 0.0;
    double T = 0.0, Q = 0.0;
    int fpS[RF_FLAP_POINTS];
    for (int g = 0; g < RF_FLAP_POINTS; g++) fpS[g] = hub || one ? station_at(r, p, r->fpX[g]) : 0;
    for (int b = 0; b < RF_NB; b++) {
        const BladeState *bs = &r->b[b];
        const int one0 = one && b == 0, loads = hub || one0;
        /* Jacobi integral (rotating-frame energy) of the in-vacuo linear system */
        if (energy) {
            const int n = r->nz;
            double e2 = 0.0;
            for (int i = 0; i < n; i++)
                for (int j = 0; j < n; j++)
                    e2 += 0.5 * bs->zd[i] * r->M[i][j] * bs->zd[j] + 0.5 * bs->z[i] * r->K[i][j] * bs->z[j];
            for (int i = 0; i < n; i++) e2 -= r->F0[i] * bs->z[i];
            jac += e2;
        }
        if (!loads && !vert && !flap && !status) continue;
        const double psi = psi0 + 2.0 * PI * b / RF_NB;
        const double c = cos(psi), sn = sin(psi);
        double th, thd, thdd;
        control_pitch_sc(r, Om, sn, c, &th, &thd, &thdd);
        /* air loads: those the step's accelerations were solved with, or (solver.outputLoads
         * = 1) re-evaluated at the state reached */
        BladeAirLoads evaluated;
        const BladeAirLoads *al = &r->airLoads[b];
        if (p->outputLoads == 1) {
            double f[RF_MAX_MODES + 1];
            BladeAeroSums sums;
            memset(&evaluated, 0, sizeof(evaluated));
            blade_forcing(r, p, in, b, psi, bs->z, bs->zd, bs->zdd, f, &sums, &evaluated, 0.0, NULL);
            al = &evaluated;
        }
        if (loads) {
            /* force summation in the rotating frame about the hub centre, then to the fixed hub
             * frame: e_x(rot) = (cos psi, sin psi, 0), e_y(rot) = (-sin psi, cos psi, 0) */
            double F[3], Mo[3], gM[RF_MAX_GAUGES][3];
            blade_loads(r, p, bs, th, thdd, al, fpS, one0 ? p->nGauges : 0, F, Mo, gM);
            if (hub) {
                out->hubForce[0] += c * F[0] - sn * F[1];
                out->hubForce[1] += sn * F[0] + c * F[1];
                out->hubForce[2] += F[2];
                out->hubMoment[0] += c * Mo[0] - sn * Mo[1];
                out->hubMoment[1] += sn * Mo[0] + c * Mo[1];
                out->hubMoment[2] += Mo[2];
            }
            if (one0) {
                for (int g = 0; g < p->nGauges; g++) {
                    out->gaugeFlapMoment[g] = -gM[g][1];
                    out->gaugeChordMoment[g] = gM[g][2];
                    out->gaugeTorsionMoment[g] = gM[g][0];
                }
            }
        }
        if (vert) out->hubForce[2] += blade_vertical_force(r, p, bs, th, thdd, al);
        T += al->thrust;
        Q += al->torque;
        if (one0) {
            for (int s = 0; s < p->nStations; s++) {
                /* the inflow now (the states the step reached), not the step's */
                out->stationInflow[s] = point_inflow(r, p, b, s, r->stX[s], sn, c);
                out->stationNormalForce[s] = al->Fz[s];
            }
            out->tipFlap = msum(&r->tipShape, SH_W, bs->z, nm);
            out->tipLag = msum(&r->tipShape, SH_V, bs->z, nm);
            out->tipTwist = msum(&r->tipShape, SH_PHI, bs->z, nm);
        }
        /* flap outputs */
        if (flap) {
            const double d = bs->z[nm], dd = bs->zd[nm], ddd = bs->zdd[nm];
            double ua = 0, uad = 0, uadd = 0;
            input_at(r, r->uNow, r->uPrev, r->uPrev2, b, r->time, 2, &ua, &uad, &uadd);
            out->flapDeflection[b] = d;
            out->flapRate[b] = dd;
            /* hinge moment: everything acting on the flap except the actuator and
             * the flap's own hinge inertia I_f delta'' (the bench load in HIL) */
            double Hin = al->hinge + r->F0[nm];
            for (int j = 0; j < nm; j++)
                Hin -= r->M[nm][j] * bs->zdd[j] + r->D[nm][j] * bs->zd[j] + r->K[nm][j] * bs->z[j];
            double Kff = r->K[nm][nm], Dff = r->D[nm][nm];
            if (p->flapModel == FLAP_COUPLED) {
                Kff -= p->actuatorStiffness;
                Dff -= p->actuatorDamping;
            }
            Hin -= Kff * d + Dff * dd;
            Hin -= r->phiThetaCoupling * thdd;
            out->hingeMoment[b] = Hin;
            /* local slopes of that hinge moment, for a bench that applies
             * H + (-Kh)(delta - delta_ref) + (-Ch)(delta' - delta'_ref) between load updates
             * (impedance feed-forward against the loop delay): quasi-steady flap aero
             * (ch_d, ch_dd at the rigid-blade UT) plus the structural centrifugal terms */
            {
                double kh = Kff, ch = Dff;
                if (p->rho > 0.0 && r->geomFlap.hasFlap) {
                    const double VRs = in->advanceRatio * Om * R * sn;
                    for (int g = 0; g < RF_FLAP_POINTS; g++) {
                        double ut = Om * r->fpX[g] + VRs;
                        kh -= r->fpW[g] * p->rho * r->geomFlap.flap.ch_d * ut * fabs(ut);
                        ch -= r->fpW[g] * p->rho * r->geomFlap.flap.ch_dd * fabs(ut);
                    }
                }
                out->hingeStiffness[b] = kh;
                out->hingeDamping[b] = ch;
            }
            if (p->flapModel == FLAP_COUPLED) {
                double tau = p->actuatorStiffness * (ua - d) + p->actuatorDamping * (uad - dd);
                out->actuatorMoment[b] = tau;
                out->actuatorPower[b] = tau * uad;
            } else {
                /* the actuator drives the flap directly: moment = I_f delta'' - H */
                double tau = r->M[nm][nm] * ddd - Hin;
                out->actuatorMoment[b] = tau;
                out->actuatorPower[b] = tau * dd;
            }
        }
    }
    if (energy) out->jacobiIntegral = jac;
    if (!status) return;
    out->azimuth = fmod(psi0, 2.0 * PI);
    if (out->azimuth < 0) out->azimuth += 2.0 * PI;
    out->thrust = T;
    out->torque = Q;
    out->power = Q * Om;
    const double q = p->rho * PI * R * R * (Om * R) * (Om * R);
    out->CT = q > 0 ? T / q : 0.0;
    out->CTsigma = out->CT / r->sigma;
    out->lambda0 = r->inflow.lambda0;
    out->lambdaC = r->inflow.lambdaC;
    out->lambdaS = r->inflow.lambdaS;
    out->collectiveUsed = r->theta0;
    out->lateralCyclicUsed = r->theta1c;
    out->longitudinalCyclicUsed = r->theta1s;
    out->flapping1c = r->lastB1c;
    out->flapping1s = r->lastB1s;
    out->trimConverged = r->trimConverged;
    out->trimStalled = r->trimStalled;
    out->trimCollectiveCap = r->trimCapSet ? r->trimCap : 0.0;
    out->modesCollective = r->modesTheta0;
    out->trimResidual = r->trimResidual;
    out->trimIterations = r->trimIterations;
    out->revolutions = (int)r->revIndex;
    out->clampCount = r->clampCount;
}

void rotor_outputs(const Rotor *r, const RotorParams *p, const RotorInputs *in, RotorOutputs *out,
                   unsigned groups)
{
    compute_outputs(r, p, in, out, groups);
}
