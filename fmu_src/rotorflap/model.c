/*
 * model.c -- RotorFlap.fmu: the variable table and the adaptor between the
 * shared FMI glue (fmu_src/common) and the rotor physics (rotor.h).
 * No physics here; no FMI calls in the physics.
 */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmu_model.h"
#include "rotor.h"

#define PI 3.14159265358979323846

typedef struct {
    RotorParams p;
    RotorInputs in;
    RotorOutputs out;
    int nb;
    /* outputs on demand: the groups (RO_* of rotor.h, OUT_WAKE) that doStep advanced past
     * and that are not yet computed; update_outputs, called by the glue before a value is
     * read, computes the group of that value only.  inStep: the inputs of the step that made
     * them, kept (inStepKept) when an input is set before they are all read. */
    unsigned outputsPending;
    int inStepKept;
    RotorInputs inStep;
    int rootType;
    int aeroModel;
    double liftSlope, cd0, cd2, cm0;
    char propertiesFile[FMU_STRING_MAX];
    char airfoilFile[FMU_STRING_MAX];
    /* calculated parameters */
    double naturalFrequency[RF_MAX_MODES];
    int modeType[RF_MAX_MODES];
    double solidity, lockNumber, hingeOffset;
    double stationRadius[RF_MAX_STATIONS];
    int wakeNodes;
    double wakeDiskInflow;
    double wakeTipX[WK_MAX_NODES], wakeTipY[WK_MAX_NODES], wakeTipZ[WK_MAX_NODES];
    double shapeRadius[RF_SHAPE_POINTS];
    double shapeW[RF_MAX_MODES * RF_SHAPE_POINTS], shapeV[RF_MAX_MODES * RF_SHAPE_POINTS],
        shapePhi[RF_MAX_MODES * RF_SHAPE_POINTS];
    Rotor rotor;
    /* the rotor keeps time relative to the start (exact for any start time); this is the
     * absolute start, added back in messages */
    double startTime;
} ModelData;

enum {
    VR_RADIUS = 1, VR_CHORD, VR_OMEGA, VR_TWIST, VR_PRECONE, VR_RHO, VR_SOUND, VR_EA,
    VR_PROPFILE, VR_ROOTTYPE, VR_ROOTOFFSET, VR_KFLAP, VR_KLAG, VR_KTOR, VR_CLAG, VR_NELEM,
    VR_NMODES, VR_FLAPMODEL, VR_FLAPENABLED, VR_FLAPMID, VR_FLAPSPAN, VR_FLAPCHORD,
    VR_FLAPOVERHANG, VR_FLAPSF, VR_FLAPIF, VR_KA, VR_CA, VR_AEROMODEL, VR_LIFTSLOPE, VR_CD0,
    VR_CD2, VR_CM0, VR_AIRFOILFILE, VR_NSTATIONS, VR_TIPLOSS, VR_INFLOW, VR_TRIMMODE,
    VR_TRIMTARGET, VR_TRIMGAIN, VR_TRIMTOL, VR_TRIMREVS, VR_STEPS, VR_MAXIT, VR_ITTOL,
    VR_NGAUGES, VR_FLAPINIT, VR_NB, VR_STRDAMP,
    VR_GAUGER = 100, VR_INITMODAL = 120,
    VR_COLL = 200, VR_LATCYC, VR_LONCYC, VR_MU, VR_SHAFT,
    VR_ACTIN = 210, VR_FLAPIN = 230,
    VR_AZ = 300, VR_HUBF = 301, VR_HUBM = 304, VR_THRUST = 307, VR_POWER, VR_TORQUE, VR_CT,
    VR_CTS, VR_TIPFLAP, VR_TIPLAG, VR_TIPTWIST, VR_L0, VR_LC, VR_LS, VR_JACOBI, VR_TCOLL,
    VR_TLAT, VR_TLON, VR_B1C, VR_B1S, VR_TCONV, VR_TRES, VR_TITER, VR_REVS, VR_CLAMPS,
    VR_FLAPDEF = 340, VR_FLAPRATE = 360, VR_HINGE = 380, VR_ACTPOW = 400, VR_ACTMOM = 420,
    VR_GFLAP = 440, VR_GCHORD = 460, VR_GTOR = 480, VR_HSTIFF = 1400, VR_HDAMP = 1420,
    VR_FREQ = 500, VR_MTYPE = 520, VR_SOLIDITY = 540, VR_LOCK, VR_HINGED,
    VR_SHAPER = 600, VR_SHAPEW = 700, VR_SHAPEV = 900, VR_SHAPEPHI = 1100,
    VR_PHHARM = 3000, VR_PHSHAPES = 3001,
    VR_WTURNS = 2000, VR_WSTEP, VR_WCORE, VR_WVISC, VR_WTIP, VR_WNEAR, VR_WFAR, VR_WDISKN,
    VR_WDISK = 2011,
    VR_WNODES = 2010, VR_WTIPX = 2100, VR_WTIPY = 2400, VR_WTIPZ = 2700,
    VR_STRADIUS = 3100, VR_STINFLOW = 3150, VR_STNORMAL = 3200, VR_TSTALL = 3300, VR_TCAP, VR_TMAXCOLL, VR_TREBUILD, VR_MODESCOLL,
    VR_UNSTEADY = 3500, VR_UA_A1, VR_UA_B1, VR_UA_A2, VR_UA_B2, VR_UA_KNC, VR_UA_TP, VR_UA_TF,
    VR_UA_TV, VR_UA_TVL, VR_UA_ETA, VR_UA_CPV, VR_UA_CN1, VR_UA_ST,
    VR_OUTLOADS = 4100,
    VR_SCHEME = 4350
};

#define OFF(f) offsetof(ModelData, f)
#define NOLIM 0, 0, 0.0, 0.0
#define LIM(a, b) 1, 1, (a), (b)
#define LO(a) 1, 0, (a), 0.0

#define PAR(nm, vr, f, unit, du, st, lim, desc)                                                  \
    {nm, vr, 1, VT_REAL, CAUS_PARAMETER, VAR_FIXED, unit, du, desc, OFF(f), st, NULL, lim}
#define IPAR(nm, vr, f, st, lim, desc)                                                           \
    {nm, vr, 1, VT_INTEGER, CAUS_PARAMETER, VAR_FIXED, NULL, NULL, desc, OFF(f), st, NULL, lim}
#define SPAR(nm, vr, f, st, desc)                                                                \
    {nm, vr, 1, VT_STRING, CAUS_PARAMETER, VAR_FIXED, NULL, NULL, desc, OFF(f), 0, st, NOLIM}
#define INP(nm, vr, n, f, unit, du, lim, desc)                                                   \
    {nm, vr, n, VT_REAL, CAUS_INPUT, VAR_CONTINUOUS, unit, du, desc, OFF(f), 0.0, NULL, lim}
#define OUT(nm, vr, n, f, unit, du, desc)                                                        \
    {nm, vr, n, VT_REAL, CAUS_OUTPUT, VAR_CONTINUOUS, unit, du, desc, OFF(f), 0.0, NULL, NOLIM}
#define IOUT(nm, vr, f, desc)                                                                    \
    {nm, vr, 1, VT_INTEGER, CAUS_OUTPUT, VAR_DISCRETE, NULL, NULL, desc, OFF(f), 0.0, NULL, NOLIM}
#define CALC(nm, vr, n, f, unit, du, desc)                                                       \
    {nm, vr, n, VT_REAL, CAUS_CALCULATED_PARAMETER, VAR_FIXED, unit, du, desc, OFF(f), 0.0, NULL, NOLIM}

#define FTLB 1.3558179483314004

static const VarDesc VARIABLES[] = {
    {"rotor.Nb", VR_NB, 1, VT_INTEGER, CAUS_OUTPUT, VAR_CONSTANT, NULL, NULL,
     "number of blades (fixed when the FMU is built)", OFF(nb), RF_NB, NULL, NOLIM},
    PAR("rotor.radius", VR_RADIUS, p.radius, "m", NULL, 5.1816, LIM(0.1, 100.0),
        "rotor radius R (MDART: 34 ft diameter)"),
    PAR("rotor.chord", VR_CHORD, p.chord, "m", NULL, 0.0492 * 5.1816, LIM(0.001, 10.0),
        "blade chord (MDART: 0.0492 R)"),
    PAR("rotor.omega", VR_OMEGA, p.omega, "rad/s", NULL, 392.0 * 2.0 * PI / 60.0, LIM(0.1, 1000.0),
        "rotor speed (MDART: 392 rpm)"),
    PAR("rotor.twist", VR_TWIST, p.twist, "rad", "deg", -10.0 * PI / 180.0, LIM(-1.5, 1.5),
        "linear twist from the blade root (root offset) to the tip"),
    PAR("rotor.precone", VR_PRECONE, p.precone, "rad", "deg", 0.0, LIM(-0.2, 0.2), "precone angle"),
    PAR("air.density", VR_RHO, p.rho, "kg/m3", NULL, 1.225, LIM(0.0, 10.0),
        "air density; 0 = vacuum"),
    PAR("air.speedOfSound", VR_SOUND, p.soundSpeed, "m/s", NULL, 340.3, LIM(1.0, 2000.0),
        "speed of sound"),
    PAR("blade.elasticAxis", VR_EA, p.elasticAxis, NULL, NULL, 0.25, LIM(0.0, 1.0),
        "elastic axis (and aerodynamic reference) aft of the leading edge, fraction of chord"),
    SPAR("blade.propertiesFile", VR_PROPFILE, propertiesFile, "",
         "sectional-property CSV (path or file: URI); empty = blade_mdart.csv from the FMU "
         "resources"),
    IPAR("blade.root.type", VR_ROOTTYPE, rootType, 1, LIM(0, 1),
         "0 cantilever (hingeless) at blade.root.offset; 1 hinge at blade.root.offset with "
         "flap, lag and torsion springs and a lag damper (equivalent bearingless root)"),
    PAR("blade.root.offset", VR_ROOTOFFSET, p.blade.rootOffset, "m", NULL, 0.25908, LIM(0.0, 100.0),
        "radius of the root clamp or hinge"),
    PAR("blade.root.flapSpring", VR_KFLAP, p.blade.flapSpring, "N.m/rad", NULL, 447.245,
        LIM(0.0, 1e12), "flap hinge spring (hinged root)"),
    PAR("blade.root.lagSpring", VR_KLAG, p.blade.lagSpring, "N.m/rad", NULL, 326828.0, LIM(0.0, 1e12),
        "lag hinge spring (hinged root)"),
    PAR("blade.root.torsionSpring", VR_KTOR, p.blade.torsionSpring, "N.m/rad", NULL, 22153.5,
        LIM(0.0, 1e12), "pitch-link / torsion spring at the root (hinged root)"),
    PAR("blade.root.lagDamping", VR_CLAG, p.blade.lagDamping, "N.m.s/rad", NULL, 1472.8,
        LIM(0.0, 1e9), "lag damper at the root (hinged root)"),
    PAR("blade.structuralDamping", VR_STRDAMP, p.structuralDamping, NULL, NULL, 0.01, LIM(0.0, 1.0),
        "viscous structural damping ratio of every blade mode (composite blade: about 1 %)"),
    IPAR("blade.nElements", VR_NELEM, p.blade.nElements, 10, LIM(1, RF_MAX_ELEMENTS),
         "number of beam finite elements"),
    IPAR("blade.nModes", VR_NMODES, p.blade.nModes, 8, LIM(0, RF_MAX_MODES),
         "number of rotating modes kept in the modal reduction; 0 = rigid blade"),
    IPAR("flap.model", VR_FLAPMODEL, p.flapModel, 1, LIM(1, 3),
         "1 coupled blade/actuator/flap (input actuator.input[i]); 2 prescribed flap motion "
         "(input flap.deflectionInput[i]); 3 hardware in the loop (measured flap.deflectionInput[i] "
         "in, flap.hingeMoment[i] out)"),
    {"flap.enabled", VR_FLAPENABLED, 1, VT_BOOLEAN, CAUS_PARAMETER, VAR_FIXED, NULL, NULL,
     "false: blades without trailing-edge flaps", OFF(p.flapEnabled), 1, NULL, NOLIM},
    PAR("flap.midspan", VR_FLAPMID, p.flapMidspan, NULL, NULL, 0.83, LIM(0.0, 1.0),
        "flap midspan location r/R (MD-900: 0.83)"),
    PAR("flap.spanLength", VR_FLAPSPAN, p.flapSpan, "m", NULL, 0.9144, LIM(0.0, 100.0),
        "flap span (MD-900: 36 in)"),
    PAR("flap.chordRatio", VR_FLAPCHORD, p.flapChordRatio, NULL, NULL, 0.35, LIM(0.0, 1.0),
        "flap chord aft of the hinge / blade chord (MD-900: 0.35)"),
    PAR("flap.overhang", VR_FLAPOVERHANG, p.flapOverhang, NULL, NULL, 0.10, LIM(0.0, 1.0),
        "aerodynamic balance: flap nose ahead of the hinge, fraction of the airfoil chord "
        "(MD-900: 0.10)"),
    PAR("flap.firstMoment", VR_FLAPSF, p.flapFirstMoment, "kg.m", NULL, 0.0, LIM(-10.0, 10.0),
        "S_f: first mass moment of the whole flap about its hinge (positive: mass aft of the "
        "hinge; default 0: mass-balanced flap, see docs/ROTOR.md)"),
    PAR("flap.inertia", VR_FLAPIF, p.flapInertia, "kg.m2", NULL, 1.24e-3, LIM(0.0, 100.0),
        "I_f: second mass moment of the whole flap about its hinge"),
    PAR("actuator.stiffness", VR_KA, p.actuatorStiffness, "N.m/rad", NULL, 81.52 * FTLB,
        LIM(0.0, 1e9), "actuator torsional stiffness k_a (Table 3: 81.52 ft lb/rad)"),
    PAR("actuator.damping", VR_CA, p.actuatorDamping, "N.m.s/rad", NULL, 0.005 * FTLB,
        LIM(0.0, 1e6), "actuator torsional damping c_a (Table 3: 0.005 ft lb s/rad)"),
    IPAR("aero.model", VR_AEROMODEL, aeroModel, 1, LIM(1, 2),
         "1 analytic section (aero.liftSlope, aero.cd0, aero.cd2, aero.cm0); 2 C81 table "
         "look-up (aero.airfoilFile)"),
    PAR("aero.liftSlope", VR_LIFTSLOPE, liftSlope, "1/rad", NULL, 5.73, LIM(0.0, 20.0),
        "section lift-curve slope (analytic model); must be > 0"),
    PAR("aero.cd0", VR_CD0, cd0, NULL, NULL, 0.01, LIM(0.0, 2.0), "profile drag at zero lift"),
    PAR("aero.cd2", VR_CD2, cd2, NULL, NULL, 0.3, LIM(0.0, 100.0), "drag polar: cd = cd0 + cd2 alpha^2"),
    PAR("aero.cm0", VR_CM0, cm0, NULL, NULL, 0.0, LIM(-1.0, 1.0),
        "pitching-moment coefficient about the quarter chord"),
    SPAR("aero.airfoilFile", VR_AIRFOILFILE, airfoilFile, "",
         "C81 airfoil table (aero.model = 2); empty = hh06.c81 from the FMU resources"),
    IPAR("aero.stations", VR_NSTATIONS, p.nStations, 20, LIM(4, RF_MAX_STATIONS),
         "number of spanwise aerodynamic stations"),
    PAR("aero.tipLoss", VR_TIPLOSS, p.tipLoss, NULL, NULL, 0.97, LIM(0.5, 1.0),
        "tip-loss factor B: no lift outboard of B R, a boundary of the station segments"),
    IPAR("aero.unsteady", VR_UNSTEADY, p.unsteady, 0, LIM(0, 2),
         "section and flap aerodynamics: 0 quasi-steady (Theodorsen with C(k) = 1); 1 "
         "attached-flow compressible indicial (Leishman-Beddoes, balanced flap); 2 indicial with "
         "Leishman-Beddoes dynamic stall (docs/AERODYNAMICS.md 7)"),
    PAR("aero.ua.A1", VR_UA_A1, p.uaA1, NULL, NULL, 0.165, LIM(0.0, 1.0),
        "wake indicial function: first amplitude (R. T. Jones; A1 + A2 <= 1)"),
    PAR("aero.ua.b1", VR_UA_B1, p.uaB1, NULL, NULL, 0.0455, LIM(0.0, 100.0),
        "wake indicial function: first exponent per semichord (times beta^2), > 0"),
    PAR("aero.ua.A2", VR_UA_A2, p.uaA2, NULL, NULL, 0.335, LIM(0.0, 1.0),
        "wake indicial function: second amplitude"),
    PAR("aero.ua.b2", VR_UA_B2, p.uaB2, NULL, NULL, 0.3, LIM(0.0, 100.0),
        "wake indicial function: second exponent per semichord (times beta^2), > 0"),
    PAR("aero.ua.kNc", VR_UA_KNC, p.uaKNc, NULL, NULL, 1.0, LIM(0.0, 100.0),
        "multiplier on the impulsive (non-circulatory) time constants, > 0"),
    PAR("aero.ua.Tp", VR_UA_TP, p.uaTp, NULL, NULL, 1.7, LIM(0.0, 1000.0),
        "dynamic stall: leading-edge pressure lag, semichords, > 0"),
    PAR("aero.ua.Tf", VR_UA_TF, p.uaTf, NULL, NULL, 3.0, LIM(0.0, 1000.0),
        "dynamic stall: separation-point lag, semichords, > 0"),
    PAR("aero.ua.Tv", VR_UA_TV, p.uaTv, NULL, NULL, 6.0, LIM(0.0, 1000.0),
        "dynamic stall: vortex-lift decay, semichords, > 0"),
    PAR("aero.ua.Tvl", VR_UA_TVL, p.uaTvl, NULL, NULL, 7.0, LIM(0.0, 1000.0),
        "dynamic stall: vortex passage over the chord, semichords, > 0"),
    PAR("aero.ua.eta", VR_UA_ETA, p.uaEta, NULL, NULL, 0.95, LIM(0.0, 1.0),
        "chord-force (leading-edge suction) recovery factor"),
    PAR("aero.ua.cpv", VR_UA_CPV, p.uaCpv, NULL, NULL, 0.20, LIM(0.0, 0.5),
        "dynamic stall: vortex centre-of-pressure travel"),
    PAR("aero.ua.cn1Scale", VR_UA_CN1, p.uaCn1Scale, NULL, NULL, 1.0, LIM(0.0, 10.0),
        "dynamic stall: multiplier on the critical normal force fitted from the table, > 0"),
    PAR("aero.ua.St", VR_UA_ST, p.uaSt, NULL, NULL, 0.19, LIM(0.0, 1.0),
        "dynamic stall: Strouhal number of secondary vortex shedding (period 2(1 - f'')/St "
        "semichords after the vortex leaves the chord); 0 = no secondary vortices"),
    IPAR("inflow.model", VR_INFLOW, p.inflowModel, 3, LIM(1, 5),
         "1 uniform momentum (Glauert); 2 Drees linear; 3 Pitt-Peters dynamic inflow; "
         "4 Peters-He finite-state dynamic wake (inflow.petersHe.*); 5 free-vortex wake (wake.*)"),
    IPAR("inflow.petersHe.maxHarmonic", VR_PHHARM, p.phMaxHarmonic, 6, LIM(1, PH_MAX_HARMONIC),
         "Peters-He (inflow.model = 4): highest azimuthal harmonic M of the inflow (>= Nb + 1 "
         "carries the Nb-1, Nb, Nb+1/rev loads)"),
    IPAR("inflow.petersHe.radialShapes", VR_PHSHAPES, p.phShapes, 3, LIM(1, PH_MAX_SHAPES),
         "Peters-He: radial shape functions per harmonic S ((2M+1) S states)"),
    PAR("wake.turns", VR_WTURNS, p.wakeTurns, NULL, NULL, 3.0, LIM(1.0, 20.0),
        "free wake (inflow.model = 5): length of the free tip vortices in rotor turns"),
    PAR("wake.azimuthStep", VR_WSTEP, p.wakeAzimuthStep, "rad", "deg", 15.0 * PI / 180.0,
        LIM(0.0, PI / 6.0),
        "free wake: time step and node spacing in wake age (a whole multiple of the rotor step "
        "2 pi/solver.stepsPerRev, at most 30 deg)"),
    PAR("wake.coreRadius", VR_WCORE, p.wakeCoreRadius, NULL, NULL, 0.1, LIM(0.0, 2.0),
        "free wake: initial vortex core radius r_c0 (Vatistas n = 2), fraction of rotor.chord"),
    PAR("wake.viscosity", VR_WVISC, p.wakeViscosity, NULL, NULL, 1000.0, LIM(1.0, 1e5),
        "free wake: eddy-viscosity coefficient delta of the core growth r_c^2 = r_c0^2 + 4 "
        "alpha_L delta nu zeta/Omega (Bhagwat-Leishman); 1 = laminar"),
    PAR("wake.tipStrength", VR_WTIP, p.wakeTipStrength, NULL, NULL, 1.0, LIM(0.0, 1.0),
        "free wake: tip-vortex circulation / peak bound circulation (the rest of the outboard "
        "circulation is trailed in the near wake)"),
    PAR("wake.nearAge", VR_WNEAR, p.wakeNearAge, "rad", "deg", 30.0 * PI / 180.0,
        LIM(0.0, PI / 2.0), "free wake: age of the trailed near-wake sheet behind each blade"),
    PAR("wake.farTurns", VR_WFAR, p.wakeFarTurns, NULL, NULL, 1.0, LIM(0.0, 10.0),
        "free wake: rigid extension of each tip vortex beyond wake.turns (its last turn "
        "repeated), turns; 0 = truncated"),
    IPAR("wake.diskProbe", VR_WDISKN, p.wakeDiskProbe, 0, LIM(0, 16),
         "free wake: radial probe lines per gap between blades for wake.diskInflow (0 = off; "
         "each line adds about 9 % to the wake's time; 12 converge the mean to 1 %)"),
    IPAR("trim.mode", VR_TRIMMODE, p.trimMode, 0, LIM(0, 1),
         "0 controls are inputs; 1 wind-tunnel trim inside the FMU (collective to "
         "trim.targetCTsigma, cyclic to zero first-harmonic flapping)"),
    PAR("trim.targetCTsigma", VR_TRIMTARGET, p.trimTargetCTsigma, NULL, NULL, 0.075,
        LIM(0.0, 0.2), "trim target thrust coefficient over solidity"),
    PAR("trim.gain", VR_TRIMGAIN, p.trimGain, NULL, NULL, 0.5, LIM(0.0, 1.0),
        "trim relaxation factor (0, 1]"),
    PAR("trim.tolerance", VR_TRIMTOL, p.trimTolerance, NULL, NULL, 1e-3, LIM(0.0, 1.0),
        "trim residual tolerance: max(|CT/sigma/target - 1|, 0.01 * first-harmonic flapping in "
        "deg)"),
    PAR("trim.maxCollective", VR_TMAXCOLL, p.trimMaxCollective, "rad", "deg", 30.0 * PI / 180.0,
        LIM(0.01, 1.0), "root collective the trim never exceeds: beyond it the thrust target is "
        "reported as unreachable (trim.stalled)"),
    {"trim.rebuildModes", VR_TREBUILD, 1, VT_BOOLEAN, CAUS_PARAMETER, VAR_FIXED, NULL, NULL,
     "true: once the trim has nearly converged (residual below 10 trim.tolerance) the modes and "
     "flap matrices are rebuilt at the trimmed collective, the state carried over (at most 3 "
     "times; blade.modesCollective); false: they stay at the initial collective",
     OFF(p.trimRebuildModes), 1, NULL, NOLIM},
    IPAR("trim.revsPerUpdate", VR_TRIMREVS, p.trimRevsPerUpdate, 1, LIM(1, 20),
         "revolutions between trim control updates"),
    IPAR("solver.stepsPerRev", VR_STEPS, p.stepsPerRev, 360, LIM(36, 7200),
         "internal integration steps per revolution (fixed azimuth grid)"),
    IPAR("solver.maxIterations", VR_MAXIT, p.maxIterations, 1, LIM(1, 50),
         "fixed-point iterations on the aerodynamic forcing per step"),
    IPAR("solver.scheme", VR_SCHEME, p.scheme, 1, LIM(0, 2),
         "time integration of the blade and flap DOFs: 0 Newmark average acceleration "
         "(trapezoidal); 1 the linear structure (modal mass, damping, stiffness, flap and "
         "actuator) propagated exactly over the step, the aerodynamic and inertial forcing "
         "linear over it; 2 the same with the forcing quadratic through the last two grid "
         "points (docs/ROTOR.md)"),
    IPAR("solver.outputLoads", VR_OUTLOADS, p.outputLoads, 0, LIM(0, 1),
         "air loads in the outputs (hub, gauge and hinge loads, aero.*): 0 those of each "
         "blade's last forcing evaluation in the step, which its accelerations were solved "
         "with (no extra pass); 1 re-evaluated at the state reached (one more pass over the "
         "blades per communication point that is read)"),
    PAR("solver.tolerance", VR_ITTOL, p.iterTolerance, NULL, NULL, 1e-6, LIM(0.0, 1.0),
        "relative convergence tolerance of the fixed-point iteration"),
    IPAR("loads.nGauges", VR_NGAUGES, p.nGauges, 0, LIM(0, RF_MAX_GAUGES),
         "number of structural-moment gauges used (loads.gaugeRadius[1..n])"),
    PAR("flap.initialDeflection", VR_FLAPINIT, p.initialFlap, "rad", "deg", 0.0,
        LIM(-1.0, 1.0), "initial flap deflection offset (all blades), for free-response studies"),
    {"loads.gaugeRadius", VR_GAUGER, RF_MAX_GAUGES, VT_REAL, CAUS_PARAMETER, VAR_FIXED, NULL, NULL,
     "gauge radius r/R of the structural-moment outputs (blade 1)", OFF(p.gaugeRadius), 0.5, NULL,
     LIM(0.0, 1.0)},
    {"blade.initialModal", VR_INITMODAL, RF_MAX_MODES, VT_REAL, CAUS_PARAMETER, VAR_FIXED, NULL,
     NULL, "initial modal displacement added to the static equilibrium (all blades)",
     OFF(p.initialModal), 0.0, NULL, LIM(-10.0, 10.0)},

    /* start 16.5 deg: the hover blade-element/momentum collective for CT/sigma = 0.075 with
     * the default blade (docs/TRIM.md), so a plain importer's first run has thrust */
    {"control.collective", VR_COLL, 1, VT_REAL, CAUS_INPUT, VAR_CONTINUOUS, "rad", "deg",
     "collective pitch theta0 at the blade root (ignored while trim.mode = 1); start 16.5 deg: "
     "hover trim estimate of the default rotor at CT/sigma = 0.075",
     OFF(in.collective), 16.5 * PI / 180.0, NULL, LIM(-1.0, 1.0)},
    INP("control.lateralCyclic", VR_LATCYC, 1, in.lateralCyclic, "rad", "deg", LIM(-1.0, 1.0),
        "lateral cyclic theta1c (ignored while trim.mode = 1)"),
    INP("control.longitudinalCyclic", VR_LONCYC, 1, in.longitudinalCyclic, "rad", "deg",
        LIM(-1.0, 1.0), "longitudinal cyclic theta1s (ignored while trim.mode = 1)"),
    INP("flight.advanceRatio", VR_MU, 1, in.advanceRatio, NULL, NULL, LIM(0.0, 0.6),
        "advance ratio mu"),
    INP("flight.shaftAngle", VR_SHAFT, 1, in.shaftAngle, "rad", "deg", LIM(-0.5, 0.5),
        "shaft angle, positive forward tilt"),
    INP("actuator.input", VR_ACTIN, RF_NB, in.actuatorInput, "rad", "deg", LIM(-0.5, 0.5),
        "actuator base angle delta_a of blade i (flap.model = 1), trailing edge down +"),
    INP("flap.deflectionInput", VR_FLAPIN, RF_NB, in.flapInput, "rad", "deg", LIM(-0.5, 0.5),
        "prescribed (flap.model = 2) or measured (flap.model = 3) flap deflection of blade i"),

    OUT("rotor.azimuth", VR_AZ, 1, out.azimuth, "rad", "deg", "azimuth of blade 1, 0 aft, [0, 2 pi)"),
    OUT("hub.force", VR_HUBF, 3, out.hubForce, "N", NULL,
        "rotor force on the hub, fixed hub frame: 1 longitudinal (aft +), 2 lateral (right +), "
        "3 vertical (up +)"),
    OUT("hub.moment", VR_HUBM, 3, out.hubMoment, "N.m", NULL,
        "rotor moment on the hub about its centre, fixed hub frame: 1 roll (about x aft), 2 "
        "pitch (about y right), 3 yaw (about z up)"),
    OUT("rotor.thrust", VR_THRUST, 1, out.thrust, "N", NULL, "aerodynamic thrust"),
    OUT("rotor.power", VR_POWER, 1, out.power, "W", NULL, "aerodynamic shaft power"),
    OUT("rotor.torque", VR_TORQUE, 1, out.torque, "N.m", NULL, "aerodynamic shaft torque"),
    OUT("rotor.CT", VR_CT, 1, out.CT, NULL, NULL, "thrust coefficient T/(rho pi R^2 (Omega R)^2)"),
    OUT("rotor.CTsigma", VR_CTS, 1, out.CTsigma, NULL, NULL, "CT / solidity"),
    OUT("blade.tipFlap", VR_TIPFLAP, 1, out.tipFlap, "m", NULL, "blade 1 tip flap deflection (up +)"),
    OUT("blade.tipLag", VR_TIPLAG, 1, out.tipLag, "m", NULL, "blade 1 tip lag deflection (lead +)"),
    OUT("blade.tipTwist", VR_TIPTWIST, 1, out.tipTwist, "rad", "deg", "blade 1 tip elastic twist"),
    OUT("inflow.lambda0", VR_L0, 1, out.lambda0, NULL, NULL, "mean inflow ratio (down +)"),
    OUT("inflow.lambdaC", VR_LC, 1, out.lambdaC, NULL, NULL, "cosine inflow gradient"),
    OUT("inflow.lambdaS", VR_LS, 1, out.lambdaS, NULL, NULL, "sine inflow gradient"),
    OUT("rotor.jacobiIntegral", VR_JACOBI, 1, out.jacobiIntegral, "J", NULL,
        "rotating-frame energy of the structural system (constant in vacuum without damping)"),
    OUT("trim.collective", VR_TCOLL, 1, out.collectiveUsed, "rad", "deg", "collective in use"),
    OUT("trim.lateralCyclic", VR_TLAT, 1, out.lateralCyclicUsed, "rad", "deg", "theta1c in use"),
    OUT("trim.longitudinalCyclic", VR_TLON, 1, out.longitudinalCyclicUsed, "rad", "deg",
        "theta1s in use"),
    OUT("trim.flapping1c", VR_B1C, 1, out.flapping1c, "rad", "deg",
        "first-harmonic cosine tip flapping of blade 1, last revolution"),
    OUT("trim.flapping1s", VR_B1S, 1, out.flapping1s, "rad", "deg",
        "first-harmonic sine tip flapping of blade 1, last revolution"),
    {"trim.converged", VR_TCONV, 1, VT_BOOLEAN, CAUS_OUTPUT, VAR_DISCRETE, NULL, NULL,
     "true when the trim residual is below trim.tolerance", OFF(out.trimConverged), 0, NULL, NOLIM},
    {"trim.stalled", VR_TSTALL, 1, VT_BOOLEAN, CAUS_OUTPUT, VAR_DISCRETE, NULL, NULL,
     "true when the thrust target lies beyond blade stall: the collective is held at "
     "trim.collectiveCap, where the thrust stopped rising (a warning says so)",
     OFF(out.trimStalled), 0, NULL, NOLIM},
    OUT("trim.collectiveCap", VR_TCAP, 1, out.trimCollectiveCap, "rad", "deg",
        "collective limit set by the trim's stall guard (0 while there is none)"),
    OUT("blade.modesCollective", VR_MODESCOLL, 1, out.modesCollective, "rad", "deg",
        "collective pitch the rotating modes and the flap matrices are built at (the initial "
        "collective; the trimmed one after trim.rebuildModes)"),
    OUT("trim.residual", VR_TRES, 1, out.trimResidual, NULL, NULL, "trim residual (see trim.tolerance)"),
    IOUT("trim.iterations", VR_TITER, out.trimIterations, "trim control updates so far"),
    IOUT("rotor.revolutions", VR_REVS, out.revolutions, "completed revolutions"),
    IOUT("aero.clampCount", VR_CLAMPS, out.clampCount,
         "airfoil table look-ups clamped at a table edge so far"),
    OUT("flap.deflection", VR_FLAPDEF, RF_NB, out.flapDeflection, "rad", "deg",
        "flap deflection delta_f of blade i (trailing edge down +)"),
    OUT("flap.rate", VR_FLAPRATE, RF_NB, out.flapRate, "rad/s", NULL, "flap rate of blade i"),
    OUT("flap.hingeMoment", VR_HINGE, RF_NB, out.hingeMoment, "N.m", NULL,
        "aerodynamic + inertial (blade motion, centrifugal) hinge moment on the flap of blade i, "
        "flap down +; excludes the actuator and the flap's own I_f delta''"),
    OUT("actuator.power", VR_ACTPOW, RF_NB, out.actuatorPower, "W", NULL,
        "power delivered by the actuator of blade i"),
    OUT("actuator.moment", VR_ACTMOM, RF_NB, out.actuatorMoment, "N.m", NULL,
        "moment the actuator applies to the flap of blade i"),
    OUT("flap.hingeStiffness", VR_HSTIFF, RF_NB, out.hingeStiffness, "N.m/rad", NULL,
        "-d(flap.hingeMoment[i])/d(delta_f): local hinge stiffness (aerodynamic + centrifugal) "
        "for impedance feed-forward on a hardware-in-the-loop bench"),
    OUT("flap.hingeDamping", VR_HDAMP, RF_NB, out.hingeDamping, "N.m.s/rad", NULL,
        "-d(flap.hingeMoment[i])/d(delta_f'): local hinge damping (aerodynamic)"),
    OUT("loads.flapMoment", VR_GFLAP, RF_MAX_GAUGES, out.gaugeFlapMoment, "N.m", NULL,
        "blade 1 flap bending moment at loads.gaugeRadius[g] (force summation, tip up +)"),
    OUT("loads.chordMoment", VR_GCHORD, RF_MAX_GAUGES, out.gaugeChordMoment, "N.m", NULL,
        "blade 1 chord bending moment at loads.gaugeRadius[g] (lead +)"),
    OUT("loads.torsionMoment", VR_GTOR, RF_MAX_GAUGES, out.gaugeTorsionMoment, "N.m", NULL,
        "blade 1 torsion moment at loads.gaugeRadius[g] (nose up +)"),

    OUT("aero.inflow", VR_STINFLOW, RF_MAX_STATIONS, out.stationInflow, NULL, NULL,
        "blade 1 at aerodynamic station j (aero.stationRadius[j]): inflow ratio lambda, "
        "positive down through the disk (0 beyond aero.stations)"),
    OUT("aero.normalForce", VR_STNORMAL, RF_MAX_STATIONS, out.stationNormalForce, "N/m", NULL,
        "blade 1 at aerodynamic station j: sectional normal force along blade z (up +), "
        "without the flap increments (0 beyond aero.stations)"),
    {"wake.nodes", VR_WNODES, 1, VT_INTEGER, CAUS_CALCULATED_PARAMETER, VAR_FIXED, NULL, NULL,
     "free wake: nodes kept on each tip vortex (age 0 at k = 1); 0 unless inflow.model = 5",
     OFF(wakeNodes), 0, NULL, NOLIM},
    OUT("wake.diskInflow", VR_WDISK, 1, wakeDiskInflow, NULL, NULL,
        "free wake: induced inflow (down +, / Omega R) averaged (r dr) over the disk between "
        "the blades (wake.diskProbe lines per gap) at the last wake step: the quantity of "
        "momentum theory; 0 when wake.diskProbe = 0"),
    OUT("wake.tipX", VR_WTIPX, WK_MAX_NODES, wakeTipX, "m", NULL,
        "free wake: blade 1's tip-vortex node k (age (k-1) wake.azimuthStep), hub frame x (aft "
        "+); 0 beyond wake.nodes"),
    OUT("wake.tipY", VR_WTIPY, WK_MAX_NODES, wakeTipY, "m", NULL,
        "free wake: blade 1's tip-vortex node k, hub frame y (right +); 0 beyond wake.nodes"),
    OUT("wake.tipZ", VR_WTIPZ, WK_MAX_NODES, wakeTipZ, "m", NULL,
        "free wake: blade 1's tip-vortex node k, hub frame z (up +); 0 beyond wake.nodes"),
    CALC("aero.stationRadius", VR_STRADIUS, RF_MAX_STATIONS, stationRadius, "m", NULL,
         "radius of aerodynamic station j (segment midpoints; B R of aero.tipLoss is a segment "
         "boundary); 0 beyond aero.stations"),
    CALC("blade.naturalFrequency", VR_FREQ, RF_MAX_MODES, naturalFrequency, "rad/s", NULL,
         "rotating natural frequencies at the initial collective, ascending; 0 where unused"),
    {"blade.modeType", VR_MTYPE, RF_MAX_MODES, VT_INTEGER, CAUS_CALCULATED_PARAMETER, VAR_FIXED,
     NULL, NULL, "1 flap, 2 lag, 3 torsion, 4 axial (dominant strain energy); 0 where unused",
     OFF(modeType), 0, NULL, NOLIM},
    CALC("rotor.solidity", VR_SOLIDITY, 1, solidity, NULL, NULL, "Nb c / (pi R)"),
    CALC("blade.lockNumber", VR_LOCK, 1, lockNumber, NULL, NULL,
         "Lock number rho a c R^4 / I_beta (about the root offset)"),
    CALC("flap.hingeOffset", VR_HINGED, 1, hingeOffset, "m", NULL,
         "flap hinge aft of the elastic axis"),
    CALC("blade.modeShapeRadius", VR_SHAPER, RF_SHAPE_POINTS, shapeRadius, NULL, NULL,
         "r/R of the exported mode-shape points"),
    CALC("blade.modeShapeFlap", VR_SHAPEW, RF_MAX_MODES * RF_SHAPE_POINTS, shapeW, "m", NULL,
         "flap deflection w of mode k at point j, index (k-1)*11 + j (mass-normalized)"),
    CALC("blade.modeShapeLag", VR_SHAPEV, RF_MAX_MODES * RF_SHAPE_POINTS, shapeV, "m", NULL,
         "lag deflection v of mode k at point j, index (k-1)*11 + j"),
    CALC("blade.modeShapeTorsion", VR_SHAPEPHI, RF_MAX_MODES * RF_SHAPE_POINTS, shapePhi, "rad",
         NULL, "elastic twist of mode k at point j, index (k-1)*11 + j"),
};

static const UnitDesc UNITS[] = {
    {"m", 0, 1, 0, 0, 0, 0, 0, 0, 1.0, NULL, 0.0},
    {"rad", 0, 0, 0, 0, 0, 0, 0, 1, 1.0, "deg", 57.29577951308232},
    {"rad/s", 0, 0, -1, 0, 0, 0, 0, 1, 1.0, NULL, 0.0},
    {"kg/m3", 1, -3, 0, 0, 0, 0, 0, 0, 1.0, NULL, 0.0},
    {"m/s", 0, 1, -1, 0, 0, 0, 0, 0, 1.0, NULL, 0.0},
    {"N", 1, 1, -2, 0, 0, 0, 0, 0, 1.0, NULL, 0.0},
    {"N.m", 1, 2, -2, 0, 0, 0, 0, 0, 1.0, NULL, 0.0},
    {"N.m/rad", 1, 2, -2, 0, 0, 0, 0, -1, 1.0, NULL, 0.0},
    {"N.m.s/rad", 1, 2, -1, 0, 0, 0, 0, -1, 1.0, NULL, 0.0},
    {"kg.m", 1, 1, 0, 0, 0, 0, 0, 0, 1.0, NULL, 0.0},
    {"kg.m2", 1, 2, 0, 0, 0, 0, 0, 0, 1.0, NULL, 0.0},
    {"W", 1, 2, -3, 0, 0, 0, 0, 0, 1.0, NULL, 0.0},
    {"J", 1, 2, -2, 0, 0, 0, 0, 0, 1.0, NULL, 0.0},
    {"N/m", 1, 0, -2, 0, 0, 0, 0, 0, 1.0, NULL, 0.0},
    {"1/rad", 0, 0, 0, 0, 0, 0, 0, -1, 1.0, NULL, 0.0},
};

/* blade 1's tip-vortex geometry into the outputs */
static void wake_outputs(ModelData *d)
{
    const int on = d->p.inflowModel == INFLOW_FREE_WAKE;
    /* without the free wake the tip-vortex outputs stay the zeros initialize wrote */
    if (!on && d->wakeNodes == 0 && d->wakeTipX[0] == 0.0) return;
    d->wakeNodes = on ? d->rotor.wakeCfg.nNodes : 0;
    d->wakeDiskInflow = on ? -d->rotor.wake.diskW / (d->p.omega * d->p.radius) : 0.0;
    for (int k = 0; k < WK_MAX_NODES; k++) {
        const int in = k < d->wakeNodes;
        d->wakeTipX[k] = in ? d->rotor.wake.tx[0][k] : 0.0;
        d->wakeTipY[k] = in ? d->rotor.wake.ty[0][k] : 0.0;
        d->wakeTipZ[k] = in ? d->rotor.wake.tz[0][k] : 0.0;
    }
}

static void set_defaults(void *data)
{
    (void)data;
}

/* value of a %XX escape digit, -1 if c is not a hex digit */
static int hex_digit(char c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

/* File parameter -> local path.  Empty: defaultName in the resources folder.  A "file:" URI
 * (file:/p, file:///p, file://localhost/p) is percent-decoded; anything else is a plain path
 * used verbatim (a '%' in a plain file name is just a character).  A URI naming another host,
 * with a bad or NUL escape, or a path too long is an error naming the parameter and its value
 * (never silently another file). */
static int resolve_file(ModelInstance *inst, const char *given, const char *resourceDir,
                        const char *defaultName, const char *param, char *out, size_t outlen)
{
    static const char FORMS[] =
        "allowed: a local path or a file: URI (file:/path, file:///path, "
        "file://localhost/path) with valid %XX escapes";
    if (given[0] == '\0') {
        if (!resourceDir) {
            fmu_log(inst, LOG_ERROR, MS_ERROR,
                    "%s is empty and the FMU has no resources folder to take %s from", param,
                    defaultName);
            return 1;
        }
        if ((size_t)snprintf(out, outlen, "%s%s", resourceDir, defaultName) >= outlen) {
            fmu_log(inst, LOG_ERROR, MS_ERROR,
                    "%s is empty and the resources path of %s is longer than %zu characters",
                    param, defaultName, outlen - 1);
            return 1;
        }
        return 0;
    }
    if (strncmp(given, "file:", 5) != 0) {
        if (strlen(given) >= outlen) {
            fmu_log(inst, LOG_ERROR, MS_ERROR, "%s = \"%s\": longer than %zu characters", param,
                    given, outlen - 1);
            return 1;
        }
        strcpy(out, given);
        return 0;
    }
    const char *s = given + 5;
    if (strncmp(s, "//", 2) == 0) {
        s += 2;
        if (strncmp(s, "localhost/", 10) == 0) s += 9;
        if (*s != '/') {
            fmu_log(inst, LOG_ERROR, MS_ERROR,
                    "%s = \"%s\": the URI names a remote host; %s", param, given, FORMS);
            return 1;
        }
    }
    if (*s != '/') {
        fmu_log(inst, LOG_ERROR, MS_ERROR, "%s = \"%s\": not an absolute file URI; %s", param,
                given, FORMS);
        return 1;
    }
    size_t n = 0;
    for (; *s; s++) {
        char c = *s;
        if (c == '%') {
            int hi = hex_digit(s[1]), lo = hi >= 0 ? hex_digit(s[2]) : -1;
            if (hi < 0 || lo < 0 || (hi == 0 && lo == 0)) {
                fmu_log(inst, LOG_ERROR, MS_ERROR,
                        "%s = \"%s\": invalid percent escape \"%.3s\" in the file URI; %s", param,
                        given, s, FORMS);
                return 1;
            }
            c = (char)(hi * 16 + lo);
            s += 2;
        }
        if (n + 1 >= outlen) {
            fmu_log(inst, LOG_ERROR, MS_ERROR, "%s = \"%s\": path longer than %zu characters",
                    param, given, outlen - 1);
            return 1;
        }
        out[n++] = c;
    }
    out[n] = '\0';
    /* "/C:/dir" -> "C:/dir" (Windows drive letter) */
    if (n >= 3 && out[0] == '/' && out[2] == ':' &&
        ((out[1] >= 'A' && out[1] <= 'Z') || (out[1] >= 'a' && out[1] <= 'z')))
        memmove(out, out + 1, n);
    return 0;
}

static ModelStatus initialize(ModelInstance *inst, void *data, const char *resourceDir,
                              double startTime)
{
    ModelData *d = (ModelData *)data;
    char err[RF_ERRLEN];
    char path[FMU_STRING_MAX + 512];
    Rotor *r = &d->rotor;
    RotorParams *p = &d->p;

    p->blade.rootType = d->rootType == 0 ? ROOT_CANTILEVER : ROOT_HINGED;
    if (resolve_file(inst, d->propertiesFile, resourceDir, "blade_mdart.csv",
                     "blade.propertiesFile", path, sizeof(path)))
        return MS_ERROR;
    if (blade_props_read_csv(path, &r->props, err, sizeof(err))) {
        fmu_log(inst, LOG_ERROR, MS_ERROR, "blade.propertiesFile = \"%s\": %s", d->propertiesFile,
                err);
        return MS_ERROR;
    }
    memset(&r->airfoil, 0, sizeof(r->airfoil));
    if (d->aeroModel == 2) {
        r->airfoil.model = AIRFOIL_C81;
        if (resolve_file(inst, d->airfoilFile, resourceDir, "hh06.c81", "aero.airfoilFile", path,
                         sizeof(path)))
            return MS_ERROR;
        if (c81_read(path, &r->airfoil.table, err, sizeof(err))) {
            fmu_log(inst, LOG_ERROR, MS_ERROR, "aero.airfoilFile = \"%s\": %s", d->airfoilFile, err);
            return MS_ERROR;
        }
        r->airfoil.liftSlope = d->liftSlope;
    } else {
        if (!(d->liftSlope > 0.0)) {
            fmu_log(inst, LOG_ERROR, MS_ERROR,
                    "aero.liftSlope = %g 1/rad: must be > 0 (allowed range (0, 20])", d->liftSlope);
            return MS_ERROR;
        }
        r->airfoil.model = AIRFOIL_ANALYTIC;
        r->airfoil.liftSlope = d->liftSlope;
        r->airfoil.cd0 = d->cd0;
        r->airfoil.cd1 = 0.0;
        r->airfoil.cd2 = d->cd2;
        r->airfoil.cm0 = d->cm0;
    }
    d->startTime = startTime;
    d->outputsPending = 0;
    d->inStepKept = 0;
    if (rotor_init(r, p, &d->in, 0.0, err, sizeof(err))) {
        fmu_log(inst, LOG_ERROR, MS_ERROR, "%s", err);
        return MS_ERROR;
    }
    /* calculated parameters */
    memset(d->naturalFrequency, 0, sizeof(d->naturalFrequency));
    memset(d->modeType, 0, sizeof(d->modeType));
    for (int k = 0; k < r->modal.nModes; k++) {
        d->naturalFrequency[k] = r->modal.freq[k];
        d->modeType[k] = r->modal.type[k];
    }
    d->solidity = r->sigma;
    {
        double Ib = 0.0;
        for (int s = 0; s < p->nStations; s++) {
            double x = r->stX[s] - p->blade.rootOffset;
            Ib += r->stProps[s].mass * x * x * r->stW[s];
        }
        d->lockNumber = Ib > 0 ? p->rho * d->liftSlope * p->chord * pow(p->radius, 4) / Ib : 0.0;
    }
    d->hingeOffset = r->hingeD;
    for (int j = 0; j < RF_MAX_STATIONS; j++) d->stationRadius[j] = j < p->nStations ? r->stX[j] : 0.0;
    for (int j = 0; j < RF_SHAPE_POINTS; j++) d->shapeRadius[j] = r->shapeR[j];
    for (int k = 0; k < RF_MAX_MODES; k++)
        for (int j = 0; j < RF_SHAPE_POINTS; j++) {
            d->shapeW[k * RF_SHAPE_POINTS + j] = r->shapeW[k][j];
            d->shapeV[k * RF_SHAPE_POINTS + j] = r->shapeV[k][j];
            d->shapePhi[k * RF_SHAPE_POINTS + j] = r->shapePhi[k][j];
        }
    /* initial accelerations consistent with the state: one zero-length evaluation */
    rotor_outputs(r, p, &d->in, &d->out, RO_ALL);
    wake_outputs(d);
    fmu_log(inst, LOG_EVENTS, MS_OK,
            "initialized: %d modes (first %.3f /rev), %d stations, %d steps/rev", r->nm,
            r->modal.freq[0] / p->omega, p->nStations, p->stepsPerRev);
    return MS_OK;
}

enum { OUT_WAKE = 64, OUT_ALL = RO_ALL | OUT_WAKE };

/* The output group of element i of a variable (i < 0: of all its elements; 0: not an output
 * computed on demand) */
static unsigned output_group(const VarDesc *v, int i)
{
    if (v->causality != CAUS_OUTPUT || v->variability == VAR_CONSTANT) return 0;
    const size_t o = v->offset;
#define IN_FIELD(f) (o >= OFF(f) && o < OFF(f) + sizeof(((const ModelData *)0)->f))
    if (IN_FIELD(out.hubForce))
        return i == 2 ? RO_HUB_VERTICAL : i < 0 ? RO_HUB | RO_HUB_VERTICAL : RO_HUB;
    if (IN_FIELD(out.hubMoment)) return RO_HUB;
    if (IN_FIELD(out.tipFlap) || IN_FIELD(out.tipLag) || IN_FIELD(out.tipTwist) ||
        IN_FIELD(out.gaugeFlapMoment) || IN_FIELD(out.gaugeChordMoment) ||
        IN_FIELD(out.gaugeTorsionMoment) || IN_FIELD(out.stationInflow) ||
        IN_FIELD(out.stationNormalForce))
        return RO_BLADE1;
    if (IN_FIELD(out.flapDeflection) || IN_FIELD(out.flapRate) || IN_FIELD(out.hingeMoment) ||
        IN_FIELD(out.actuatorPower) || IN_FIELD(out.actuatorMoment) ||
        IN_FIELD(out.hingeStiffness) || IN_FIELD(out.hingeDamping))
        return RO_FLAP;
    if (IN_FIELD(out.jacobiIntegral)) return RO_ENERGY;
    if (IN_FIELD(out)) return RO_STATUS;
    return OUT_WAKE;
#undef IN_FIELD
}

/* Computes the output groups g at the state reached, with the inputs of the step that reached
 * it.  Never publishes a non-finite output: the state can overflow in the products of the
 * loads while staying finite, and then the outputs last computed stay and the read fails. */
static ModelStatus compute_groups(ModelInstance *inst, ModelData *d, unsigned g)
{
    if (g & RO_HUB) g |= RO_HUB_VERTICAL & d->outputsPending; /* hub.force[3] is computed too */
    d->outputsPending &= ~g;
    const RotorOutputs prev = d->out;
    if (g & RO_ALL)
        rotor_outputs(&d->rotor, &d->p, d->inStepKept ? &d->inStep : &d->in, &d->out, g & RO_ALL);
    if (g & OUT_WAKE) wake_outputs(d);
    /* the hub loads alone (the usual read at every step): checked directly */
    if (!(g & ~(unsigned)(RO_HUB | RO_HUB_VERTICAL)) && fmu_all_finite(d->out.hubForce, 3) &&
        fmu_all_finite(d->out.hubMoment, 3))
        return MS_OK;
    for (size_t k = 0; k < sizeof(VARIABLES) / sizeof(VARIABLES[0]); k++) {
        const VarDesc *v = &VARIABLES[k];
        if (v->type != VT_REAL || v->causality != CAUS_OUTPUT || !(output_group(v, -1) & g))
            continue;
        const double *x = (const double *)((const char *)d + v->offset);
        if (fmu_all_finite(x, v->count)) continue;
        for (int i = 0; i < v->count; i++) {
            if (isfinite(x[i])) continue;
            char name[128];
            if (v->count > 1) snprintf(name, sizeof name, "%s[%d]", v->name, i + 1);
            else snprintf(name, sizeof name, "%s", v->name);
            fmu_log(inst, LOG_ERROR, MS_ERROR,
                    "the solution diverged in the step to t = %g s: output %s = %g; reduce the "
                    "step (solver.stepsPerRev) or check the inputs",
                    d->startTime + d->rotor.time, name, x[i]);
            d->out = prev;
            return MS_ERROR;
        }
    }
    return MS_OK;
}

/* Outputs on demand (ModelInfo.updateOutputs).  Before element `index` of `what` is read:
 * computes its group if a step left it pending (the force summation over the blades only when
 * a hub load is read, only its normal part for hub.force[3] alone, blade 1's gauges and
 * stations only when one of those is read, and so on).  Before an input is set (what ==
 * NULL): keeps the inputs of the step, so the pending groups need not be computed now. */
static ModelStatus update_outputs(ModelInstance *inst, void *data, const VarDesc *what,
                                  int index, int *updated)
{
    ModelData *d = (ModelData *)data;
    *updated = 0;
    if (!d->outputsPending) return MS_OK;
    if (!what) {
        if (!d->inStepKept) {
            d->inStep = d->in;
            d->inStepKept = 1;
        }
        return MS_OK;
    }
    const unsigned g = output_group(what, index) & d->outputsPending;
    if (!g) return MS_OK;
    *updated = 1;
    return compute_groups(inst, d, g);
}

static ModelStatus do_step(ModelInstance *inst, void *data, double t, double h)
{
    ModelData *d = (ModelData *)data;
    char err[RF_ERRLEN];
    (void)t;
    const int wasStalled = d->rotor.trimStalled;
    if (rotor_step(&d->rotor, &d->p, &d->in, d->rotor.time + h, err, sizeof(err))) {
        d->outputsPending = 0; /* the outputs last computed stay */
        if (d->startTime != 0.0)
            fmu_log(inst, LOG_ERROR, MS_ERROR, "%s (times counted from the start time %.17g s)",
                    err, d->startTime);
        else
            fmu_log(inst, LOG_ERROR, MS_ERROR, "%s", err);
        return MS_ERROR;
    }
    d->outputsPending = OUT_ALL;
    d->inStepKept = 0;
    if (d->rotor.trimStalled && !wasStalled) {
        if (compute_groups(inst, d, RO_STATUS) != MS_OK) return MS_ERROR;
        fmu_log(inst, LOG_WARNING, MS_WARNING,
                "trim: trim.targetCTsigma = %g is beyond blade stall: the thrust fell as the "
                "collective rose above %.2f deg, where C_T/sigma = %.4f; the collective is held "
                "there (trim.collectiveCap). Lower trim.targetCTsigma or flight.shaftAngle, or "
                "give airfoil tables that reach the angles of attack (aero.clampCount = %d)",
                d->p.trimTargetCTsigma, d->out.trimCollectiveCap * 180.0 / PI, d->out.CTsigma,
                d->out.clampCount);
    }
    if (d->rotor.stepClamps > 0) {
        const Rotor *r = &d->rotor;
        fmu_log(inst, LOG_WARNING, MS_WARNING,
                "aero: %d airfoil look-ups beyond the table in the step to t = %.6g s, held at "
                "the table edge (aero.clampCount = %d); first: blade %d at r/R = %.3f, "
                "Mach = %.3f, alpha = %.2f deg, delta = %.2f deg",
                r->stepClamps, d->startTime + r->time, r->clampCount, r->clampBlade, r->clampR, r->clampMach,
                r->clampAlpha * 180.0 / PI, r->clampDelta * 180.0 / PI);
    }
    return MS_OK;
}

/* A state from fmi2DeSerializeFMUstate: the counts and bounds of the rotor (rotor_state.c). */
static ModelStatus check_state(ModelInstance *inst, const void *data, int initialized)
{
    const ModelData *d = (const ModelData *)data;
    char err[RF_ERRLEN];
    if (!initialized) return MS_OK; /* initialize rebuilds everything derived */
    if (rotor_check_state(&d->rotor, &d->p, err, sizeof err)) {
        fmu_log(inst, LOG_ERROR, MS_ERROR, "FMU state rejected: %s", err);
        return MS_ERROR;
    }
    if ((d->aeroModel == 2) != (d->rotor.airfoil.model == AIRFOIL_C81) ||
        (d->rootType == 0) != (d->p.blade.rootType == ROOT_CANTILEVER) ||
        d->rotor.modal.cfg.rootType != d->p.blade.rootType) {
        fmu_log(inst, LOG_ERROR, MS_ERROR,
                "FMU state rejected: aero.model / blade.root.type do not match the derived data");
        return MS_ERROR;
    }
    return MS_OK;
}

const ModelInfo MODEL_INFO = {
    "RotorFlap",
    "RotorFlap",
    "Elastic helicopter rotor with actuated trailing-edge flaps (MDART / MD-900 defaults)",
    "RotorFlap developers",
    "0.1.0",
    VARIABLES,
    sizeof(VARIABLES) / sizeof(VARIABLES[0]),
    UNITS,
    sizeof(UNITS) / sizeof(UNITS[0]),
    sizeof(ModelData),
    NULL, /* <SourceFiles>: the build lists what it copies */
    2.0 * PI / (392.0 * 2.0 * PI / 60.0) / 360.0,
    1.0,
    set_defaults,
    initialize,
    do_step,
    NULL,
    NULL,
    check_state,
    NULL, /* no output depends directly on an input: outputs change only in fmi2DoStep */
    1,    /* reads blade_mdart.csv / hh06.c81 from resources/ */
    update_outputs,
};
