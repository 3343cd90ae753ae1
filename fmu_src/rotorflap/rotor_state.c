/*
 * rotor_state.c -- consistency check of a Rotor restored from FMU-state bytes.
 *
 * An FMU state is a byte copy of the model struct; before the glue accepts one it asks the
 * model to check every count and bound the physics uses as an array bound, loop limit or
 * divisor (modes, DOFs, stations, gauges, property rows, table sizes, pivots, the nominal
 * step and the step grid) against its capacity and against the parameters it was derived
 * from.  A state that passes can be stepped without reading outside an array or looping
 * forever.  Pure physics side: no FMI.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "rotor_internal.h"

#define PI 3.14159265358979323846

#define FAIL(...)                                                                          \
    do {                                                                                   \
        snprintf(err, errlen, __VA_ARGS__);                                                \
        return 1;                                                                          \
    } while (0)

static int check_grid(const C81Grid *g, const char *name, int k, char *err, size_t errlen)
{
    if (g->nAlpha < 2 || g->nAlpha > C81_MAX_ALPHA || g->nMach < 1 || g->nMach > C81_MAX_MACH)
        FAIL("airfoil table %s[%d]: %d x %d entries, allowed 2..%d x 1..%d", name, k + 1, g->nAlpha,
             g->nMach, C81_MAX_ALPHA, C81_MAX_MACH);
    for (int i = 0; i < g->nAlpha; i++)
        if (!isfinite(g->alpha[i]) || (i > 0 && !(g->alpha[i] > g->alpha[i - 1])))
            FAIL("airfoil table %s[%d]: angles of attack not finite and ascending", name, k + 1);
    for (int j = 0; j < g->nMach; j++)
        if (!isfinite(g->mach[j]) || (j > 0 && !(g->mach[j] > g->mach[j - 1])))
            FAIL("airfoil table %s[%d]: Mach numbers not finite and ascending", name, k + 1);
    for (int i = 0; i < g->nAlpha; i++)
        for (int j = 0; j < g->nMach; j++)
            if (!isfinite(g->v[i][j])) FAIL("airfoil table %s[%d]: value not finite", name, k + 1);
    return 0;
}

static int check_airfoil(const AirfoilData *a, char *err, size_t errlen)
{
    if (a->model != AIRFOIL_ANALYTIC && a->model != AIRFOIL_C81)
        FAIL("airfoil model %d, allowed 1 (analytic) or 2 (C81)", (int)a->model);
    if (!isfinite(a->liftSlope) || !isfinite(a->cd0) || !isfinite(a->cd1) || !isfinite(a->cd2) ||
        !isfinite(a->cm0))
        FAIL("analytic airfoil coefficients not finite");
    if (a->model != AIRFOIL_C81) return 0;
    const C81Table *t = &a->table;
    if (t->nDelta < 1 || t->nDelta > C81_MAX_DELTA)
        FAIL("airfoil table: %d flap blocks, allowed 1..%d", t->nDelta, C81_MAX_DELTA);
    if (t->hasCh != 0 && t->hasCh != 1) FAIL("airfoil table: hinge-moment flag %d", t->hasCh);
    for (int k = 0; k < t->nDelta; k++) {
        if (!isfinite(t->delta[k]) || (k > 0 && !(t->delta[k] > t->delta[k - 1])))
            FAIL("airfoil table: flap deflections not finite and ascending");
        if (check_grid(&t->cl[k], "cl", k, err, errlen) || check_grid(&t->cd[k], "cd", k, err, errlen) ||
            check_grid(&t->cm[k], "cm", k, err, errlen) ||
            (t->hasCh && check_grid(&t->ch[k], "ch", k, err, errlen)))
            return 1;
    }
    return 0;
}

/* pivots of an n x n LU factorization with partial pivoting: piv[i] in [i, n) */
static int check_pivots(const int *piv, int n, const char *what, char *err, size_t errlen)
{
    for (int i = 0; i < n; i++)
        if (piv[i] < i || piv[i] >= n) FAIL("%s: pivot %d = %d, allowed %d..%d", what, i + 1, piv[i], i, n - 1);
    return 0;
}

int rotor_check_state(const Rotor *r, const RotorParams *p, char *err, size_t errlen)
{
    if (rotor_check_params(p, err, errlen)) return 1;
    if (blade_props_check(&r->props, err, errlen)) return 1;
    if (check_airfoil(&r->airfoil, err, errlen)) return 1;

    const BladeModal *m = &r->modal;
    const int modesWanted = p->blade.nModes == 0 ? 1 : p->blade.nModes;
    if (m->nModes != modesWanted || m->cfg.nModes != modesWanted)
        FAIL("modal reduction holds %d modes, blade.nModes = %d asks for %d", m->nModes,
             p->blade.nModes, modesWanted);
    if (m->nElements != p->blade.nElements || m->cfg.nElements != p->blade.nElements)
        FAIL("modal reduction holds %d elements, blade.nElements = %d", m->nElements,
             p->blade.nElements);
    if (m->nDof < m->nModes || m->nDof > RF_MAX_DOF)
        FAIL("modal reduction: %d free DOFs, allowed %d..%d", m->nDof, m->nModes, RF_MAX_DOF);
    for (int k = 0; k < m->nModes; k++) {
        if (m->type[k] < MODE_FLAP || m->type[k] > MODE_AXIAL)
            FAIL("mode %d: type %d, allowed 1..4", k + 1, m->type[k]);
        if (!isfinite(m->freq[k])) FAIL("mode %d: frequency not finite", k + 1);
    }
    for (int e = 0; e <= m->nElements; e++)
        if (!isfinite(m->xNode[e]) || (e > 0 && !(m->xNode[e] > m->xNode[e - 1])))
            FAIL("modal reduction: element nodes not finite and ascending");

    const int nm = p->blade.nModes == 0 ? 0 : m->nModes;
    if (r->nm != nm) FAIL("%d modes in use, blade.nModes = %d", r->nm, p->blade.nModes);
    if (r->nz != nm + (p->flapEnabled ? 1 : 0))
        FAIL("%d DOFs per blade, expected %d (modes + flap)", r->nz, nm + (p->flapEnabled ? 1 : 0));
    const int ns = (p->flapEnabled && p->flapModel == FLAP_COUPLED) ? r->nz : r->nm;
    if (check_pivots(r->piv, ns, "effective matrix", err, errlen)) return 1;
    if (p->scheme >= RF_SCHEME_EXACT) { /* solver.scheme = 1, 2: the propagators */
        for (int k = 0; k < 4 * ns * ns; k++)
            if (!isfinite(r->expPhi[k]) ||
                (k < 2 * ns * ns && (!isfinite(r->expG0[k]) || !isfinite(r->expG1[k]) ||
                                     !isfinite(r->expMKD[k]) || !isfinite(r->expQ0[k]) ||
                                     !isfinite(r->expQm[k]) || !isfinite(r->expQ1[k]))) ||
                (k < ns * ns && !isfinite(r->expMinv[k])))
                FAIL("solver.scheme = 1: structural propagator not finite");
    }
    if ((r->geom.hasFlap != 0) || (r->geomFlap.hasFlap != (p->flapEnabled ? 1 : 0)))
        FAIL("section geometry flags do not match flap.enabled = %d", p->flapEnabled);

    /* the stations are derived from the parameters (rotor_init): recomputed bit for bit, so a
     * station count or geometry edited to another allowed value is refused too */
    {
        double x[RF_MAX_STATIONS], w[RF_MAX_STATIONS];
        if (rotor_station_layout(p, x, w, err, errlen)) return 1;
        for (int s = 0; s < p->nStations; s++)
            if (!(r->stX[s] == x[s]) || !(r->stW[s] == w[s]))
                FAIL("aerodynamic station %d at %g m (weight %g m) does not follow aero.stations = %d, "
                     "aero.tipLoss = %g, rotor.radius = %g m and blade.root.offset = %g m",
                     s + 1, r->stX[s], r->stW[s], p->nStations, p->tipLoss, p->radius,
                     p->blade.rootOffset);
        /* and their inertia, the blade table integrated over each segment (rotor_init) */
        for (int s = 0; s < p->nStations; s++) {
            SectionProps sp;
            blade_props_average(&r->props, x[s] - 0.5 * w[s], x[s] + 0.5 * w[s], &sp);
            if (memcmp(&sp, &r->stProps[s], sizeof sp) != 0)
                FAIL("aerodynamic station %d: section properties (mass %g kg/m) are not the blade "
                     "table's over its segment (%g kg/m)", s + 1, r->stProps[s].mass, sp.mass);
        }
    }
    /* the nominal step is derived from the parameters: recomputed bit for bit */
    const double hN = 2.0 * PI / (p->omega * p->stepsPerRev);
    if (!(r->hNominal == hN))
        FAIL("nominal step %g s, solver.stepsPerRev = %d and rotor.omega = %g give %g s", r->hNominal,
             p->stepsPerRev, p->omega, hN);
    /* time and the step grid: time lies in [t0 + k hN, t0 + (k + 1) hN] */
    if (!isfinite(r->time) || !isfinite(r->t0) || r->stepIndex < 0 ||
        r->stepIndex > (long)(1e15 / (p->stepsPerRev > 0 ? p->stepsPerRev : 1)))
        FAIL("time %g s, grid start %g s, step index %ld: invalid", r->time, r->t0, r->stepIndex);
    const double tk = r->t0 + (double)r->stepIndex * hN, slack = 1e-6 * hN + 1e-12 * fabs(r->time);
    if (!(r->time >= tk - slack) || !(r->time <= tk + hN + slack))
        FAIL("time %.17g s is not on the step grid (step %ld of %g s from %.17g s)", r->time,
             r->stepIndex, hN, r->t0);
    if (!isfinite(r->tNow) || !isfinite(r->tPrev) || !isfinite(r->tPrev2) || r->tNow > r->time)
        FAIL("input history times invalid");
    if (r->nHist < 0 || r->nHist > 2) FAIL("input history length %d, allowed 0..2", r->nHist);
    if (r->revIndex < 0 || r->revInTrimBlock < 0 || r->revInTrimBlock > p->trimRevsPerUpdate ||
        r->trimIterations < 0 || r->clampCount < 0 || r->stepClamps < 0 || r->clampBlade < 0 ||
        r->clampBlade > RF_NB || (r->trimConverged != 0 && r->trimConverged != 1))
        FAIL("revolution/trim counters invalid");
    for (int b = 0; b < RF_NB; b++) {
        const BladeState *bs = &r->b[b];
        if (!isfinite(bs->hPrev) || bs->hPrev < 0.0 || bs->hPrev > hN * (1.0 + 1e-6))
            FAIL("blade %d: previous step %g s, allowed 0..%g s", b + 1, bs->hPrev, hN);
        for (int i = 0; i <= RF_MAX_MODES; i++)
            if (!isfinite(bs->z[i]) || !isfinite(bs->zd[i]) || !isfinite(bs->zdd[i]) ||
                !isfinite(bs->zddPrev[i]) || !isfinite(bs->u[i]) || !isfinite(bs->uPrev[i]))
                FAIL("blade %d DOF %d: state not finite", b + 1, i + 1);
    }
    if (!isfinite(r->inflow.lambda0) || !isfinite(r->inflow.lambdaC) || !isfinite(r->inflow.lambdaS) ||
        !isfinite(r->theta0) || !isfinite(r->theta1c) || !isfinite(r->theta1s))
        FAIL("inflow or control state not finite");
    if (p->inflowModel == INFLOW_FREE_WAKE && rotor_wake_check_state(r, p, err, errlen)) return 1;
    /* the indicial model's fitted static tables carry their own sizes */
    if (p->unsteady >= 1 && ua_check_params(&r->uaParams, err, errlen)) return 1;
    if (p->inflowModel == INFLOW_PETERS_HE) { /* the counts its loops run to */
        const PetersHeState *ph = &r->ph;
        const int M = p->phMaxHarmonic, S = p->phShapes;
        if (ph->maxHarmonic != M || ph->nShapes != S || ph->nCos != (M + 1) * S ||
            ph->nSin != M * S)
            FAIL("Peters-He state sized M = %d, S = %d (%d + %d states); "
                 "inflow.petersHe.maxHarmonic = %d, radialShapes = %d", ph->maxHarmonic,
                 ph->nShapes, ph->nCos, ph->nSin, M, S);
        if (ph->nPts < 0 || ph->nPts > PH_MAX_POINTS || (ph->hasTau != 0 && ph->hasTau != 1))
            FAIL("Peters-He state: %d cached points (allowed 0..%d), flag %d", ph->nPts,
                 PH_MAX_POINTS, ph->hasTau);
        for (int k = 0; k < ph->nCos; k++)
            if (!isfinite(ph->alpha[k])) FAIL("Peters-He state alpha[%d] not finite", k);
        for (int k = 0; k < ph->nSin; k++)
            if (!isfinite(ph->beta[k])) FAIL("Peters-He state beta[%d] not finite", k);
    }
    return 0;
}
