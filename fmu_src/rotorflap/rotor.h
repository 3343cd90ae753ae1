/*
 * rotor.h -- the assembled rotor: Nb identical elastic blades (modal
 * reduction of blade_fe), a trailing-edge flap with its own hinge DOF and
 * actuator on each, section and flap aerodynamics, inflow, wind-tunnel trim
 * and fixed-frame hub loads.  Explicit inputs, parameters, states and
 * outputs (OpenFAST style).  Pure physics: no FMI.  Plain data throughout.
 */
#ifndef ROTOR_H
#define ROTOR_H

#include <stddef.h>
#include "rf_limits.h"
#include "blade_fe.h"
#include "airfoil.h"
#include "inflow.h"
#include "flap_dyn.h"
#include "peters_he.h"
#include "wake.h"
#include "unsteady.h"

#define RF_FLAP_POINTS 4     /* Gauss points over the flap span */
#define RF_SHAPE_POINTS 11   /* points of the exported mode shapes */
/* aerodynamic points of one blade: stations 0..nStations-1, then flap Gauss point g at
 * index RF_MAX_STATIONS + g (the index used by Rotor.lamDist and BladeAeroSums) */
#define RF_AERO_POINTS (RF_MAX_STATIONS + RF_FLAP_POINTS)
/* unsteady-aerodynamics points of one blade (aero.unsteady >= 1): the RF_AERO_POINTS (flap
 * points with the flapped section), then the flap points' unflapped base section at
 * RF_AERO_POINTS + g (the flap increment is the difference, as in airfoil.c) */
#define RF_UA_POINTS (RF_AERO_POINTS + RF_FLAP_POINTS)

typedef enum { FLAP_COUPLED = 1, FLAP_PRESCRIBED = 2, FLAP_HIL = 3 } FlapModel;
/* solver.scheme: 0 Newmark average acceleration (trapezoidal) for the whole equation; 1 the
 * linear structure (M, D, K) propagated exactly, the forcing linear over the step; 2 the same
 * with the forcing quadratic through its values at the step's end and the last two grid
 * points */
typedef enum { RF_SCHEME_NEWMARK = 0, RF_SCHEME_EXACT = 1, RF_SCHEME_EXACT2 = 2 } RfScheme;

typedef struct {
    /* rotor */
    double radius, chord, omega, twist, precone;
    double rho, soundSpeed;
    double elasticAxis;      /* chord fraction aft of the leading edge (0.25 = quarter chord) */
    /* blade structure */
    BladeConfig blade;       /* radius, omega, theta0, twist, precone are filled from the above */
    double structuralDamping; /* viscous modal damping ratio of every blade mode */
    /* flap */
    int flapModel;
    int flapEnabled;         /* 0: blade without flap (no flap DOF) */
    double flapMidspan;      /* r/R */
    double flapSpan;         /* m */
    double flapChordRatio;   /* hinge to trailing edge, fraction of chord */
    double flapOverhang;     /* ahead of the hinge, fraction of chord */
    double flapFirstMoment;  /* S_f, kg m, whole flap, about the hinge */
    double flapInertia;      /* I_f, kg m2, whole flap, about the hinge */
    double actuatorStiffness, actuatorDamping;
    /* aerodynamics */
    int nStations;
    int inflowModel;         /* InflowModel */
    double tipLoss;          /* B: lift acts only inboard of B R (1 = none); B R is a segment
                                boundary of the station layout (docs/AERODYNAMICS.md) */
    int phMaxHarmonic;       /* Peters-He (inflow.model = 4): highest harmonic M */
    int phShapes;            /* Peters-He: radial shape functions per harmonic S */
    /* free-vortex wake (inflow.model = 5), docs/WAKE.md */
    double wakeTurns;        /* wake length, rotor turns */
    double wakeAzimuthStep;  /* wake step / node spacing in age, rad */
    double wakeCoreRadius;   /* initial vortex core radius, fraction of the chord */
    double wakeViscosity;    /* eddy-viscosity coefficient delta of the core growth */
    double wakeTipStrength;  /* tip vortex / peak bound circulation */
    double wakeNearAge;      /* near-wake (trailed sheet) age, rad */
    double wakeFarTurns;     /* rigid far-wake extension, turns */
    int wakeDiskProbe;       /* disk-probe lines per gap between blades (0: off) */
    /* trim */
    int trimMode;            /* 0 controls as inputs, 1 wind-tunnel trim */
    double trimTargetCTsigma;
    double trimGain;         /* relaxation 0 < g <= 1 */
    double trimTolerance;    /* on CT/sigma (relative) and flapping (rad) */
    int trimRevsPerUpdate;
    double trimMaxCollective; /* rad: root collective the trim never exceeds (deep stall) */
    int trimRebuildModes;     /* 1: modes rebuilt at the trim's collective when it nearly settles */
    /* unsteady aerodynamics (docs/AERODYNAMICS.md 7): aero.unsteady 0 quasi-steady, 1 attached
     * indicial, 2 with dynamic stall; the aero.ua.* constants (unsteady.h UaParams) */
    int unsteady;
    double uaA1, uaB1, uaA2, uaB2, uaKNc, uaTp, uaTf, uaTv, uaTvl, uaEta, uaCpv, uaCn1Scale, uaSt;
    /* solver */
    int stepsPerRev;
    int maxIterations;
    double iterTolerance;
    int scheme;              /* time integration of the blade DOFs (RF_SCHEME_*) */
    int outputLoads;         /* air loads in the outputs: 0 those of the step's last evaluation
                                (Rotor.airLoads), 1 re-evaluated at the state reached */
    /* free-response initial perturbations (added to the static equilibrium) */
    double initialModal[RF_MAX_MODES];
    double initialFlap;
    /* loads */
    int nGauges;
    double gaugeRadius[RF_MAX_GAUGES]; /* r/R */
} RotorParams;

typedef struct {
    double collective, lateralCyclic, longitudinalCyclic; /* theta0, theta1c, theta1s */
    double advanceRatio, shaftAngle;                      /* shaft angle: forward tilt + */
    double actuatorInput[RF_NB];                          /* delta_a */
    double flapInput[RF_NB];                              /* prescribed / measured delta_f */
} RotorInputs;

/* Air loads of one blade from its last forcing evaluation in a step (the ones its
 * accelerations were solved with): per station and flap point, and their sums */
typedef struct {
    double Fz[RF_MAX_STATIONS], Fy[RF_MAX_STATIONS], Mx[RF_MAX_STATIONS];
    double fpFz[RF_FLAP_POINTS], fpMx[RF_FLAP_POINTS];
    double hinge, thrust, torque;
} BladeAirLoads;

typedef struct {
    double azimuth;
    double hubForce[3], hubMoment[3];
    double thrust, power, torque, CT, CTsigma;
    double flapDeflection[RF_NB], flapRate[RF_NB], hingeMoment[RF_NB], actuatorPower[RF_NB];
    double actuatorMoment[RF_NB];
    double hingeStiffness[RF_NB], hingeDamping[RF_NB]; /* -dH/d(delta), -dH/d(delta') (HIL feed-forward) */
    double tipFlap, tipLag, tipTwist;          /* blade 1 tip deflections (m, m, rad) */
    double gaugeFlapMoment[RF_MAX_GAUGES], gaugeChordMoment[RF_MAX_GAUGES],
        gaugeTorsionMoment[RF_MAX_GAUGES];     /* blade 1, N m */
    double lambda0, lambdaC, lambdaS;
    double jacobiIntegral;                     /* rotating-frame energy, all blades (J) */
    double collectiveUsed, lateralCyclicUsed, longitudinalCyclicUsed;
    double flapping1c, flapping1s;             /* first-harmonic tip flapping of the last revolution, rad */
    int trimConverged;
    int trimStalled;                           /* 1: the thrust target is beyond blade stall */
    double trimCollectiveCap;                  /* rad; the stall guard's collective limit (0: none) */
    double modesCollective;                    /* rad; the collective the modes are built at */
    double trimResidual;
    int trimIterations;
    int revolutions;
    int clampCount;                            /* table look-ups clamped so far */
    /* blade 1 at each aerodynamic station (0 beyond nStations): inflow ratio lambda used
     * (down +) and sectional normal force (blade z, N/m, without the flap increments) */
    double stationInflow[RF_MAX_STATIONS], stationNormalForce[RF_MAX_STATIONS];
} RotorOutputs;

/* Unsteady state of one aerodynamic point (rotor_unsteady.c): the indicial state at the end of
 * the last accepted step, the secant input rates du/ds over that step, and whether the point
 * was in the quasi-steady fallback (reverse flow, |alpha| > 45 deg, low speed) */
typedef struct {
    UaState st;
    double duds[UA_NIN];
    int active;
} UaPoint;

/* Per-blade dynamic state: z = (q[0..nm-1], delta_f) */
typedef struct {
    double z[RF_MAX_MODES + 1], zd[RF_MAX_MODES + 1], zdd[RF_MAX_MODES + 1];
    double zddPrev[RF_MAX_MODES + 1]; /* accelerations one step back (predictor) */
    double hPrev;                     /* that step's length; 0 before the first step */
    double u[RF_MAX_MODES + 1];       /* solver.scheme = 1: the forcing M z'' + D z' + K z of the
                                         solved DOFs that z'' was solved with */
    double uPrev[RF_MAX_MODES + 1];   /* and one step back (predictor) */
} BladeState;

typedef struct {
    /* derived at initialization */
    BladeProps props;
    BladeModal modal;
    AirfoilData airfoil;
    SectionGeom geom, geomFlap;
    int nm, nz;                       /* modes, DOFs per blade (nm + flap) */
    double sigma;                     /* solidity */
    double stX[RF_MAX_STATIONS], stW[RF_MAX_STATIONS];
    BladeShape stShape[RF_MAX_STATIONS];
    SectionProps stProps[RF_MAX_STATIONS];
    double stTheta[RF_MAX_STATIONS];  /* built-in pitch (twist) at the station */
    double stCosTheta[RF_MAX_STATIONS], stSinTheta[RF_MAX_STATIONS]; /* its cos and sin */
    /* the stations' shapes U, V, V', W, W', PHI (RF_PQ_*) by pairs of stations, the pair
     * innermost: stPairQ[s / 2][mode][component][s % 2] (SIMD over two stations) */
    double stPairQ[(RF_MAX_STATIONS + 1) / 2][RF_MAX_MODES][6][2];
    double fpX[RF_FLAP_POINTS], fpW[RF_FLAP_POINTS];
    BladeShape fpShape[RF_FLAP_POINTS];
    double fpTheta[RF_FLAP_POINTS];
    BladeShape tipShape;
    BladeShape gaugeShape[RF_MAX_GAUGES];
    /* per-blade structural matrices in (q, delta): M z'' + D z' + K z = F0 + f */
    double M[RF_MAX_MODES + 1][RF_MAX_MODES + 1];
    double D[RF_MAX_MODES + 1][RF_MAX_MODES + 1];
    double K[RF_MAX_MODES + 1][RF_MAX_MODES + 1];
    double F0[RF_MAX_MODES + 1];
    double phiThetaCoupling;          /* flap-row coefficient of the control pitch acceleration */
    double hingeD;                    /* flap hinge aft of the elastic axis, m */
    double modesTheta0;               /* rad: the collective the modes and flap matrices are built at */
    int modeRebuilds;                 /* times they were rebuilt at the trim's collective */
    int rebuildPending;               /* the trim asks for a rebuild at the end of this step */
    int trimConvergedOnce;            /* the trim has converged once: no more rebuilds (a later
                                         one would disturb e.g. a controller's identification) */
    /* Newmark effective matrix for the nominal step */
    double hNominal;
    double Aeff[(RF_MAX_MODES + 1) * (RF_MAX_MODES + 1)];
    int piv[RF_MAX_MODES + 1];
    /* solver.scheme = 1 (RF_SCHEME_EXACT): the exact propagator of the linear structure over
     * the nominal step, y1 = Phi y0 + G0 u0 + G1 (u1 - u0) for y = (z, z') of the ns solved DOFs
     * and the forcing u linear over the step, all column-major: expPhi (2 ns x 2 ns), expG0 =
     * G0 - G1 and expG1 (2 ns x ns); the accelerations at the step's end, z'' = M^-1 u -
     * M^-1 [K D] y: expMinv (ns x ns), expMKD (ns x 2 ns) */
    double expPhi[4 * (RF_MAX_MODES + 1) * (RF_MAX_MODES + 1)];
    double expG0[2 * (RF_MAX_MODES + 1) * (RF_MAX_MODES + 1)];
    double expG1[2 * (RF_MAX_MODES + 1) * (RF_MAX_MODES + 1)];
    double expMinv[(RF_MAX_MODES + 1) * (RF_MAX_MODES + 1)];
    double expMKD[2 * (RF_MAX_MODES + 1) * (RF_MAX_MODES + 1)];
    /* solver.scheme = 2: y1 = Phi y0 + Q0 u0 + Qm u(-h) + Q1 u1 (column-major, 2 ns x ns) */
    double expQ0[2 * (RF_MAX_MODES + 1) * (RF_MAX_MODES + 1)];
    double expQm[2 * (RF_MAX_MODES + 1) * (RF_MAX_MODES + 1)];
    double expQ1[2 * (RF_MAX_MODES + 1) * (RF_MAX_MODES + 1)];
    /* unsteady aerodynamics (aero.unsteady >= 1): constants with the static fit of the section
     * table, the sections without and with the flap */
    UaParams uaParams;
    UaSection uaSec, uaSecFlap;
    /* exported mode shapes */
    double shapeR[RF_SHAPE_POINTS];
    double shapeW[RF_MAX_MODES][RF_SHAPE_POINTS], shapeV[RF_MAX_MODES][RF_SHAPE_POINTS],
        shapePhi[RF_MAX_MODES][RF_SHAPE_POINTS];

    /* states */
    double t0;                        /* start time */
    long stepIndex;                   /* internal grid index of the current time */
    double time;
    BladeState b[RF_NB];
    UaPoint ua[RF_NB][RF_UA_POINTS];  /* indicial states (aero.unsteady >= 1) */
    BladeAirLoads airLoads[RF_NB];    /* each blade's last forcing evaluation (outputs) */
    InflowState inflow;               /* linear inflow (models 1-3); first-harmonic fit otherwise */
    /* distributed inflow (inflow.model >= 4): total inflow ratio lambda (positive down, by
     * Omega R) at each blade's aerodynamic points (index: RF_AERO_POINTS), written by the
     * inflow module in rotor_inflow_update() and read by the section aerodynamics */
    double lamDist[RF_NB][RF_AERO_POINTS];
    PetersHeState ph;                 /* Peters-He wake states (inflow.model = 4) */
    WakeConfig wakeCfg;               /* free-vortex wake (inflow.model = 5): configuration */
    WakeState wake;                   /* and state (rotor_wake.c, wake.h) */
    double ctFiltered, clFiltered, cmFiltered; /* aerodynamic coefficients fed to the inflow */
    /* input history for extrapolation (actuator and prescribed flap inputs) */
    double uPrev[RF_NB], uPrev2[RF_NB], dPrev[RF_NB], dPrev2[RF_NB];
    double tPrev, tPrev2;
    int nHist;
    double uNow[RF_NB], dNow[RF_NB], tNow;
    /* trim */
    double theta0, theta1c, theta1s;
    double revAccCT, revAccB1c, revAccB1s, revAccN;
    int revInTrimBlock;
    long revIndex;
    double trimJ[3][3];
    int trimConverged, trimIterations;
    /* stall guard (docs/TRIM.md): controls and CT/sigma at the previous update, consecutive
     * updates whose collective increase lowered the thrust, the collective cap once stall is
     * detected (trimCapSet), and whether the target lies beyond it (trimStalled);
     * trimFallStrikes: consecutive updates with the collective up and the thrust down */
    double trimPrevX[3], trimPrevCT, trimCapCandidate, trimCap, trimFallStart;
    int trimHavePrev, trimStallStrikes, trimCapSet, trimStalled, trimFallStrikes;
    double trimResidual, trimResidualPrev, lastCTsigma, lastB1c, lastB1s;
    int clampCount;
    /* the last rotor_step: clamped look-ups and the first of them (for a warning) */
    int stepClamps, clampBlade;
    double clampR, clampMach, clampAlpha, clampDelta; /* r/R, Mach, rad, rad */
} Rotor;

/* Builds everything derived from the parameters and sets the initial state.
 * Returns 0 or nonzero with err naming parameter, value and allowed range. */
int rotor_init(Rotor *r, const RotorParams *p, const RotorInputs *in, double startTime,
               char *err, size_t errlen);

/* Advances from r->time to tEnd on the fixed azimuth grid (partial steps at
 * the ends).  Inputs are those set for this communication interval. */
int rotor_step(Rotor *r, const RotorParams *p, const RotorInputs *in, double tEnd, char *err,
               size_t errlen);

/* Output groups of rotor_outputs: each is computed only when asked for (outputs on demand).
 * RO_HUB: hubForce, hubMoment (the force summation over all blades); RO_BLADE1: blade 1's
 * gauge moments, tip deflections, stationInflow and stationNormalForce; RO_FLAP: the flap
 * and actuator outputs of every blade; RO_ENERGY: jacobiIntegral; RO_STATUS: everything
 * else (azimuth, thrust, power, inflow, trim and counters: no pass over the stations);
 * RO_HUB_VERTICAL: hubForce[2] alone (3 of the 16 modal sums per station; included in
 * RO_HUB, with the same value). */
enum {
    RO_HUB = 1, RO_BLADE1 = 2, RO_FLAP = 4, RO_ENERGY = 8, RO_STATUS = 16, RO_HUB_VERTICAL = 32,
    RO_ALL = 63
};

/* Computes the output groups `groups` (RO_*) at the current time (no state change); the
 * fields of the other groups are left as they are.  Each value is the same whichever other
 * groups are computed with it. */
void rotor_outputs(const Rotor *r, const RotorParams *p, const RotorInputs *in, RotorOutputs *out,
                   unsigned groups);

/* The aerodynamic stations' radii x and segment lengths w (m) for the parameters; 0 or
 * nonzero with err (aero.tipLoss inboard of the root). */
int rotor_station_layout(const RotorParams *p, double *x, double *w, char *err, size_t errlen);

/* Rebuilds the modes, shapes and structural matrices at the collective theta0 and carries
 * every blade's state over (mass-weighted projection of the deflections onto the new modes;
 * the flap DOF unchanged).  0 or nonzero with err. */
int rotor_rebuild_modes(Rotor *r, const RotorParams *p, double theta0, char *err, size_t errlen);

/* Fills default parameters (MDART / MD-900). */
void rotor_default_params(RotorParams *p);

/* Checks parameters: 0 or nonzero with a message. */
int rotor_check_params(const RotorParams *p, char *err, size_t errlen);

/* Checks a Rotor restored from FMU-state bytes (rotor_state.c): every count and bound
 * against its capacity and the parameters p.  0 or nonzero with a message. */
int rotor_check_state(const Rotor *r, const RotorParams *p, char *err, size_t errlen);

#endif
