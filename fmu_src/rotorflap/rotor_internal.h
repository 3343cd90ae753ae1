/* rotor_internal.h -- shared between rotor.c (dynamics, loads) and
 * rotor_trim.c (inflow update, revolution bookkeeping, wind-tunnel trim). */
#ifndef ROTOR_INTERNAL_H
#define ROTOR_INTERNAL_H

#include "rotor.h"

typedef struct {
    double thrust;    /* aerodynamic force along z, N */
    double rollM;     /* sum Fz * x * sin(psi) */
    double pitchM;    /* -sum Fz * x * cos(psi) */
    double torque;    /* -sum Fy * x */
    double hinge;     /* aerodynamic hinge moment, N m */
    int clamped;
    /* the first clamped look-up: r/R, Mach, angle of attack (rad), flap deflection (rad) */
    double clampR, clampMach, clampAlpha, clampDelta;
    /* (last, not cleared per call: every entry in use is written) per aerodynamic point (index as Rotor.lamDist: stations, then RF_MAX_STATIONS + flap
     * Gauss point), at the state the sums were taken: the distributed-inflow modules' inputs.
     * Stations carry the whole section; flap points only the flap increment. */
    double Fz[RF_AERO_POINTS];    /* normal force per span, N/m (blade z, up +, after tip loss) */
    double gamma[RF_AERO_POINTS]; /* bound circulation Gamma = c U cl / 2, m^2/s (Kutta-Joukowski) */
    double UT[RF_AERO_POINTS], UP[RF_AERO_POINTS]; /* section velocities, m/s (airfoil.h) */
} BladeAeroSums;

/* parameter checks: on failure fill err (in scope) and return 1 */
#define CHECK(cond, ...)                                                                       \
    do {                                                                                       \
        if (!(cond)) {                                                                         \
            snprintf(err, errlen, __VA_ARGS__);                                                \
            return 1;                                                                          \
        }                                                                                      \
    } while (0)

/* modal sum of one shape component */
static inline double msum(const BladeShape *sh, int comp, const double *q, int nm)
{
    double v = 0.0;
    for (int k = 0; k < nm; k++) v += sh->q[k][comp] * q[k];
    return v;
}

/* inflow states over one step of length h ending with blade 1 at azimuth psi1 (rad, from
 * the start; the blades' states are those at the end of the step) from the blades'
 * aerodynamic sums.  Returns 0, or nonzero with err filled (a distributed model that failed). */
int rotor_inflow_update(Rotor *r, const RotorParams *p, const RotorInputs *in,
                        const BladeAeroSums *sums, double h, double psi1,
                        const InflowState *start, char *err, size_t errlen);

/* solver.scheme = 1 with Pitt-Peters inflow: saves the states at the step's start in *start
 * and sets r->inflow to the explicit Euler prediction at its end (the rates from the loads at
 * the start, r->ctFiltered etc.), which the step's air loads use; rotor_inflow_update with
 * that start then takes the trapezoidal (Heun) update, second order like the exact structural
 * step.  Returns 1 when it did (start filled), 0 otherwise (the update is the explicit Euler
 * step with the states at the start, start not needed). */
int rotor_inflow_predict(Rotor *r, const RotorParams *p, const RotorInputs *in, double h,
                         InflowState *start);

/* Peters-He adaptor (rotor_peters_he.c): initial states (uniform momentum inflow for the
 * thrust coefficient ct0) with lamDist and the first-harmonic fit filled, and the update
 * over one step: the states and the fit (arguments as rotor_inflow_update; lamDist is
 * written by rotor_ph_predict / rotor_ph_current below). */
void rotor_ph_start(Rotor *r, const RotorParams *p, const RotorInputs *in, double ct0);
int rotor_ph_update(Rotor *r, const RotorParams *p, const RotorInputs *in,
                    const BladeAeroSums *sums, double h, double psi1, char *err, size_t errlen);
/* inflow.model = 4 only (else nothing).  Before a step of length h ending with blade 1 at
 * psi1: lamDist at the step end, where the section loads of the step are evaluated (the states
 * extrapolated linearly over h).  After the last step of rotor_step: lamDist at the current
 * time with the current states (what the outputs' section loads see). */
void rotor_ph_predict(Rotor *r, const RotorParams *p, const RotorInputs *in, double h,
                      double psi1);
void rotor_ph_current(Rotor *r, const RotorParams *p, const RotorInputs *in);
/* free-vortex wake adaptor (rotor_wake.c, inflow.model = 5): parameter check; initial wake
 * and lamDist (at the initial blade state); update after each step (0 or nonzero with err) */
int rotor_wake_check(const RotorParams *p, char *err, size_t errlen);
int rotor_wake_check_state(const Rotor *r, const RotorParams *p, char *err, size_t errlen);
void rotor_wake_init(Rotor *r, const RotorParams *p, const RotorInputs *in);
int rotor_wake_update(Rotor *r, const RotorParams *p, const RotorInputs *in,
                      const BladeAeroSums *sums, double psi1, char *err, size_t errlen);

/* per-revolution averages (CT, first-harmonic flapping) and the trim update */
void rotor_revolution_bookkeeping(Rotor *r, const RotorParams *p, const RotorInputs *in,
                                  const BladeAeroSums *sums, double psi1, double h);

/* ---- unsteady aerodynamics adaptor (rotor_unsteady.c; docs/AERODYNAMICS.md 7.8) ---- */

/* Default aero.unsteady (0) and aero.ua.* constants into p. */
void rotor_ua_default_params(RotorParams *p);

/* Builds r->uaParams (constants, checked; static fit of the section model), r->uaSec and
 * r->uaSecFlap when p->unsteady >= 1.  0, or nonzero with err naming the parameter. */
int rotor_ua_init(Rotor *r, const RotorParams *p, char *err, size_t errlen);

/* Adds the unsteady increment of aerodynamic point idx (RF_UA_POINTS index; flapped: the
 * section with the flap) of blade b to the quasi-steady loads sl of the section state ss:
 *   dt > 0: from the committed state r->ua[b][idx] advanced by dt to ss (a trial: nothing is
 *           stored unless commit is given, then commit[idx] receives the advanced state);
 *   dt = 0: from the committed state at ss (outputs; no change);
 *   dt < 0: commit[idx] is set to the steady state at ss (initialization); no increment.
 * No-op while p->unsteady = 0. */
void rotor_ua_section(const Rotor *r, const RotorParams *p, int b, int idx, int flapped,
                      const SectionState *ss, double dt, UaPoint *commit, SectionLoads *sl);

#endif
