/*
 * wake.h -- free-vortex wake of a rotor (lifting line + rolled-up tip vortices + a short
 * trailed near wake), time-marched along the characteristics psi = zeta.
 *
 * Self-contained (it knows nothing of the rotor model): explicit inputs (the blades'
 * lifting-line points and segment edges in the hub frame, their bound circulation, the free
 * stream, the rotor speed), a plain-data state of fixed capacity (no pointers: an FMU state is
 * a memcpy of it) and outputs (the induced velocity at every lifting-line point of every blade,
 * the tip-vortex geometry).  Hub frame: x aft, y right, z up; the rotor turns about +z
 * (counter-clockwise seen from above).  Equations, scheme, sources: docs/WAKE.md.
 */
#ifndef WAKE_H
#define WAKE_H

#include "rf_limits.h"

#define WK_MAX_BLADES RF_NB
#define WK_MAX_PTS RF_MAX_STATIONS      /* lifting-line points (stations) per blade */
#define WK_MAX_NODES 300                /* tip-vortex nodes per blade (age 0 first) */
#define WK_MAX_NEAR 12                  /* near-wake segments along the age */
#define WK_ALPHA_L 1.25643              /* Lamb-Oseen constant (Bhagwat-Leishman core growth) */

/* configuration (derived from the parameters once) */
typedef struct {
    int nb;              /* blades */
    int nPts;            /* lifting-line points per blade */
    int nNodes;          /* tip-vortex nodes kept per blade, ages 0 .. (nNodes - 1) dpsi */
    int nFar;            /* nodes of the rigid far-wake extension per blade (0: none) */
    int nNear;           /* near-wake segments along the age (trailers) */
    double dpsi;         /* wake step = node spacing in age, rad */
    double omega;        /* rotor speed about +z, rad/s */
    double rc0sq;        /* initial core radius squared, m^2 */
    double rcBoundSq;    /* core radius squared of the bound vortices, m^2 (half the chord:
                            a lifting line stands for a chord, nothing is closer than that) */
    double coreGrowth;   /* 4 alpha_L delta nu / Omega: d(rc^2)/d(zeta), m^2/rad */
    double tipStrength;  /* tip vortex = tipStrength x peak bound circulation */
    double nearAge;      /* age of the near wake, rad */
    double refSpeed;     /* Omega R: the scale of the divergence check, m/s */
    double refLength;    /* R */
    double gammaTau;     /* time constant of the circulation filter, s (0: none) */
    int diskLines;       /* disk probe: radial lines per gap between blades (0: none) */
} WakeConfig;

/* the blades at one instant: the explicit inputs */
typedef struct {
    /* lifting-line points (where the induced velocity is wanted), hub frame, m */
    double px[WK_MAX_BLADES][WK_MAX_PTS], py[WK_MAX_BLADES][WK_MAX_PTS],
        pz[WK_MAX_BLADES][WK_MAX_PTS];
    /* edges of the lifting-line segments: point s lies on segment [edge s, edge s + 1];
     * edge nPts is the tip, where the tip vortex is released */
    double ex[WK_MAX_BLADES][WK_MAX_PTS + 1], ey[WK_MAX_BLADES][WK_MAX_PTS + 1],
        ez[WK_MAX_BLADES][WK_MAX_PTS + 1];
    double gamma[WK_MAX_BLADES][WK_MAX_PTS]; /* bound circulation of segment s, m^2/s */
    double vinf[3];                          /* free stream in the hub frame, m/s */
} WakeInputs;

typedef struct {
    /* tip-vortex nodes (SoA), node 0 released at the tip at the last wake step */
    double tx[WK_MAX_BLADES][WK_MAX_NODES], ty[WK_MAX_BLADES][WK_MAX_NODES],
        tz[WK_MAX_BLADES][WK_MAX_NODES];
    double tg[WK_MAX_BLADES][WK_MAX_NODES]; /* circulation of segment k (node k -> k + 1) */
    double vtx[WK_MAX_BLADES][WK_MAX_NODES], vty[WK_MAX_BLADES][WK_MAX_NODES],
        vtz[WK_MAX_BLADES][WK_MAX_NODES]; /* node velocities of the last corrector, m/s */
    WakeInputs last;      /* the blades at the last wake step */
    double tLast;         /* time of the last wake step, s */
    /* induced velocity at the points from everything but the blade's own near field, at the
     * last wake step (A) and predicted for the next one (B); interpolated in between */
    double wA[WK_MAX_BLADES][WK_MAX_PTS][3], wB[WK_MAX_BLADES][WK_MAX_PTS][3];
    double w[WK_MAX_BLADES][WK_MAX_PTS][3]; /* total induced velocity, last evaluation, m/s */
    double gf[WK_MAX_BLADES][WK_MAX_PTS]; /* filtered bound circulation (the wake's input) */
    double tCall;         /* time of the last call, s */
    long steps;           /* wake steps taken */
    double maxSpeed;      /* largest node speed of the last step, m/s (diagnostic) */
    double diskW;         /* disk probe: area-weighted mean induced velocity normal to the hub
                           * plane (z, m/s) over lines between the blades, at the last wake step
                           * (all sources); 0 without the probe */
} WakeState;

/* Sets the state to a rigid helical wake: the tip-vortex nodes on the paths the tips followed
 * at the present blade deflections, convected by the free stream plus a uniform induced
 * velocity vi (m/s, down +), every segment with circulation gamma0; then evaluates the
 * induced velocities at the points (in->gamma used for the blades' own bound and near
 * wake).  t: the time, s. */
void wake_init(WakeState *ws, const WakeConfig *c, const WakeInputs *in, double vi,
               double gamma0, double t);

/* Advances to time t with the blades in `in` (at time t): when a wake step is due
 * (t >= tLast + dpsi/Omega) marches the tip vortices one step (Heun predictor-corrector,
 * docs/WAKE.md), then evaluates the induced velocity at every point (ws->w).  Returns 0, or
 * nonzero when the wake diverged (non-finite or absurd node velocity or position).
 * The bound circulation the wake sees is in->gamma smoothed over neighbouring points (1-2-1)
 * and low-passed in time (gammaTau): the explicit lifting-line / near-wake loop is otherwise
 * unstable for its station-to-station modes (docs/WAKE.md). */
int wake_update(WakeState *ws, const WakeConfig *c, const WakeInputs *in, double t);

/* Core radius squared at wake age zeta (rad): rc0^2 + coreGrowth zeta (Squire / Bhagwat &
 * Leishman 2000). */
double wake_core_radius_sq(const WakeConfig *c, double zeta);

/* Peak bound circulation of blade b (the signed value of largest magnitude over the
 * points) and its point index. */
double wake_peak_circulation(const WakeConfig *c, const WakeInputs *in, int b, int *idx);

/* Biot-Savart kernel (exported for the tests): adds to (u, v, w)[i] the velocity induced at
 * target i (i < nt) by the ns straight segments (a -> b) of circulation g and core radius
 * squared rc2 (Vatistas n = 2 desingularization; rc2 = 0: the singular classical segment). */
void wake_segments_velocity(int nt, const double *x, const double *y, const double *z, int ns,
                            const double *ax, const double *ay, const double *az,
                            const double *bx, const double *by, const double *bz,
                            const double *g, const double *rc2, double *u, double *v,
                            double *w);
/* the same in single precision (the node marching and the slow part at the blades) */
void wake_segments_velocity_f(int nt, const float *x, const float *y, const float *z, int ns,
                              const float *ax, const float *ay, const float *az,
                              const float *bx, const float *by, const float *bz,
                              const float *g, const float *rc2, float *u, float *v, float *w);

#endif
