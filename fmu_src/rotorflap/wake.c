/*
 * wake.c -- free-vortex wake: Biot-Savart kernel, source lists, time marching.
 * Equations, scheme and sources: wake.h and docs/WAKE.md.
 */
#include "wake.h"

#include <math.h>
#include <stdlib.h>
#include <assert.h>
#include <string.h>

#define WK_PI 3.14159265358979323846
#ifndef WK_FAR_TRAILERS
#define WK_FAR_TRAILERS 4 /* lumped far inboard sheet: trailers per blade (>= 2) */
#endif
#ifndef WK_SMOOTH
#define WK_SMOOTH 1.0 /* 1: 1-2-1 smoothing of the circulation across the span; 0: none */
#endif
#ifndef WK_FAR_FINE_TURNS
#define WK_FAR_FINE_TURNS 0.5 /* far inboard sheet: turns at the wake step, then ~45 deg */
#endif
#define WK_TINY 1e-300 /* keeps 0/0 (a target on a segment end, a zero-length segment) at 0 */
#define WK_TINY_F 1e-30f /* the same in single precision */

/* ------------------------------------------------------------------ */
/* Biot-Savart kernel                                                 */

/*
 * Straight segment a -> b of circulation G, target p, r0 = b - a, r1 = p - a, r2 = p - b:
 *   v = G/(4 pi) (r1 x r2) [r0.(r1/|r1| - r2/|r2|)] / sqrt(|r1 x r2|^4 + (rc^2 |r0|^2)^2)
 * which is the classical segment (rc = 0) times the Vatistas n = 2 factor
 * h^2 / sqrt(h^4 + rc^4), h = |r1 x r2| / |r0| the distance from the segment's line.
 * Loop over segments outside, targets inside: no reduction, no branch (vectorizes).
 *
 * One body, two precisions: wake_segments_velocity (double: the blades' own near field, the
 * disk probe, the tests against the closed forms) and wake_segments_velocity_f (single: the
 * marching of the tip-vortex nodes, every node against every segment twice per wake step,
 * about 80 % of the wake's cost, and the slow part at the blades), where SSE2 runs four floats
 * per instruction instead of two doubles.  Single precision carries about 1e-6 m in the
 * coordinates of a wake tens of metres long and 1e-4 of a segment's velocity (test against the
 * closed form), far below the marching's own time-discretization error.
 */
#define WK_SEGMENT_KERNEL(NAME, T, SQRT, TINY)                                                  \
    void NAME(int nt, const T *restrict x, const T *restrict y, const T *restrict z, int ns,    \
              const T *restrict ax, const T *restrict ay, const T *restrict az,                 \
              const T *restrict bx, const T *restrict by, const T *restrict bz,                 \
              const T *restrict g, const T *restrict rc2, T *restrict u, T *restrict v,         \
              T *restrict w)                                                                    \
    {                                                                                           \
        const T k4 = (T)(1.0 / (4.0 * WK_PI));                                                  \
        for (int j = 0; j < ns; j++) {                                                          \
            const T Ax = ax[j], Ay = ay[j], Az = az[j], Bx = bx[j], By = by[j], Bz = bz[j];     \
            const T r0x = Bx - Ax, r0y = By - Ay, r0z = Bz - Az;                                \
            const T L2 = r0x * r0x + r0y * r0y + r0z * r0z;                                     \
            const T e2 = rc2[j] * L2, e4 = e2 * e2;                                             \
            const T gk = g[j] * k4;                                                             \
            for (int i = 0; i < nt; i++) {                                                      \
                const T r1x = x[i] - Ax, r1y = y[i] - Ay, r1z = z[i] - Az;                      \
                const T r2x = x[i] - Bx, r2y = y[i] - By, r2z = z[i] - Bz;                      \
                const T cx = r1y * r2z - r1z * r2y;                                             \
                const T cy = r1z * r2x - r1x * r2z;                                             \
                const T cz = r1x * r2y - r1y * r2x;                                             \
                const T c2 = cx * cx + cy * cy + cz * cz;                                       \
                const T n1 = SQRT(r1x * r1x + r1y * r1y + r1z * r1z);                           \
                const T n2 = SQRT(r2x * r2x + r2y * r2y + r2z * r2z);                           \
                /* r0.(r1/n1 - r2/n2) / sqrt(..) with one division */                           \
                const T d = (r0x * r1x + r0y * r1y + r0z * r1z) * n2 -                          \
                            (r0x * r2x + r0y * r2y + r0z * r2z) * n1;                           \
                const T k = gk * d / (n1 * n2 * SQRT(c2 * c2 + e4) + TINY);                     \
                u[i] += k * cx;                                                                 \
                v[i] += k * cy;                                                                 \
                w[i] += k * cz;                                                                 \
            }                                                                                   \
        }                                                                                       \
    }

WK_SEGMENT_KERNEL(wake_segments_velocity, double, sqrt, WK_TINY)
WK_SEGMENT_KERNEL(wake_segments_velocity_f, float, sqrtf, WK_TINY_F)

double wake_core_radius_sq(const WakeConfig *c, double zeta)
{
    return c->rc0sq + c->coreGrowth * fmax(zeta, 0.0);
}

double wake_peak_circulation(const WakeConfig *c, const WakeInputs *in, int b, int *idx)
{
    double g = 0.0;
    int k = 0;
    for (int s = 0; s < c->nPts; s++)
        if (fabs(in->gamma[b][s]) > fabs(g)) {
            g = in->gamma[b][s];
            k = s;
        }
    if (idx) *idx = k;
    return g;
}

/* ------------------------------------------------------------------ */
/* source segments (scratch, not state)                               */

typedef struct {
    int n, cap;
    double *ax, *ay, *az, *bx, *by, *bz, *g, *rc2;
    /* per blade: [blockStart, blockEnd) is the blade's own near field (near wake, young tip
     * vortex incl. the live segment) followed by its bound vortex; the slow sums of the blade
     * skip it; [blockStart, boundStart) is what the fast sums evaluate every call */
    int blockStart[WK_MAX_BLADES], boundStart[WK_MAX_BLADES], blockEnd[WK_MAX_BLADES];
} Segs;

static int segs_alloc(Segs *S, int cap)
{
    memset(S, 0, sizeof(*S));
    double *m = (double *)calloc((size_t)cap * 8, sizeof(double));
    if (!m) return 1;
    S->cap = cap;
    S->ax = m;
    S->ay = m + cap;
    S->az = m + 2 * cap;
    S->bx = m + 3 * cap;
    S->by = m + 4 * cap;
    S->bz = m + 5 * cap;
    S->g = m + 6 * cap;
    S->rc2 = m + 7 * cap;
    return 0;
}

static void segs_free(Segs *S) { free(S->ax); }

static void seg_add(Segs *S, double ax, double ay, double az, double bx, double by, double bz,
                    double g, double rc2)
{
    const int j = S->n++;
    S->ax[j] = ax;
    S->ay[j] = ay;
    S->az[j] = az;
    S->bx[j] = bx;
    S->by[j] = by;
    S->bz[j] = bz;
    S->g[j] = g;
    S->rc2[j] = rc2;
}

/* segments of build_sources: all (full), or the blades' own blocks only (near wake, the
 * young tip vortex of at most nNear + 1 segments, the bound vortex) */
static int segs_capacity(const WakeConfig *c, int full)
{
    const int block = (c->nPts + 1) * c->nNear + c->nNear + 2 + c->nPts;
    const int rest = (WK_FAR_TRAILERS + 1) * (c->nNodes + c->nFar); /* tip vortex, far sheet */
    return c->nb * (block + (full ? rest : 0));
}

/* tip-vortex polyline of one blade: tip -> node 0 -> ... -> node N-1 -> far extension */
typedef struct {
    double *x, *y, *z; /* nNodes + nFar + 1 points (scratch) */
} Poly;

/* fills the polyline of blade b from its nodes and the tip point; the rigid far wake beyond
 * the last node repeats the last free turn, shifted per turn by d (m) */
static void build_poly(const WakeConfig *c, const double *nx, const double *ny, const double *nz,
                       double tipx, double tipy, double tipz, const double *d, Poly *P)
{
    const int N = c->nNodes;
    P->x[0] = tipx;
    P->y[0] = tipy;
    P->z[0] = tipz;
    for (int k = 0; k < N; k++) {
        P->x[k + 1] = nx[k];
        P->y[k + 1] = ny[k];
        P->z[k + 1] = nz[k];
    }
    const int per = (int)lround(2.0 * WK_PI / c->dpsi);
    for (int m = 1; m <= c->nFar; m++) {
        const int k = N + m, src = k - per; /* polyline index (node index + 1) */
        const int ok = src >= 1;
        P->x[k] = ok ? P->x[src] + d[0] : P->x[N];
        P->y[k] = ok ? P->y[src] + d[1] : P->y[N];
        P->z[k] = ok ? P->z[src] + d[2] : P->z[N];
    }
}

/* the point of blade b's lifting line at radial distance rad (re: the edges' radial distances,
 * increasing), linear between the edges */
static void edge_point(const WakeInputs *in, int b, int np, const double *re, double rad,
                       double *q)
{
    int e = 0;
    while (e < np - 1 && re[e + 1] < rad) e++;
    const double f = (rad - re[e]) / fmax(re[e + 1] - re[e], 1e-12);
    q[0] = in->ex[b][e] + f * (in->ex[b][e + 1] - in->ex[b][e]);
    q[1] = in->ey[b][e] + f * (in->ey[b][e + 1] - in->ey[b][e]);
    q[2] = in->ez[b][e] + f * (in->ez[b][e + 1] - in->ez[b][e]);
}

/*
 * All source segments at one instant: for each blade its block (near wake, the first nNear + 1
 * tip-vortex segments including the live one from the tip to node 0, the bound vortex), then
 * the rest of every tip vortex and its far extension.  nodes: per blade arrays (stride
 * WK_MAX_NODES); tg: their circulations; w: the induced velocity at the points (near-wake
 * convection); phase: age of node 0 (rad); gLive: circulation of the live segment per blade.
 */
static void build_sources(const WakeConfig *c, const WakeInputs *in,
                          const double (*nx)[WK_MAX_NODES], const double (*ny)[WK_MAX_NODES],
                          const double (*nz)[WK_MAX_NODES], const double (*tg)[WK_MAX_NODES],
                          const double (*w)[WK_MAX_PTS][3], double phase, const double *gLive,
                          int blocksOnly, Poly *polys, Segs *S)
{
    const int np = c->nPts, nn = c->nNear, N = c->nNodes;
    const int nTip = N + (c->nFar > 0 ? c->nFar : 0); /* segments of a polyline */
    const int nFast = nn + 1 < nTip ? nn + 1 : nTip;
    S->n = 0;
    const double dzn = c->nearAge / nn;
    /* far-wake shift per turn: free stream plus the mean induced velocity at the points (the
     * far helix of momentum theory moves with about the disk's mean induced velocity) */
    double wm[3] = {0.0, 0.0, 0.0};
    for (int b = 0; b < c->nb; b++)
        for (int s = 0; s < np; s++)
            for (int d = 0; d < 3; d++) wm[d] += w[b][s][d] / (c->nb * np);
    const double trev = 2.0 * WK_PI / c->omega;
    const double dfar[3] = {(in->vinf[0] + wm[0]) * trev, (in->vinf[1] + wm[1]) * trev,
                            (in->vinf[2] + wm[2]) * trev};
    for (int b = 0; b < c->nb; b++) {
        S->blockStart[b] = S->n;
        /* near wake: trailers from every edge, strengths the steps of the bound circulation
         * (the whole trailed sheet, outboard of the peak too: it rolls up into the tip vortex
         * only at the end of the near wake) */
        for (int e = 0; e <= np; e++) {
            const double gin = e > 0 ? in->gamma[b][e - 1] : 0.0;
            const double gout = e < np ? in->gamma[b][e] : 0.0;
            const double ge = gin - gout;
            if (ge == 0.0) continue;
            const int s0 = e > 0 ? e - 1 : 0, s1 = e < np ? e : np - 1;
            const double wx = 0.5 * (w[b][s0][0] + w[b][s1][0]),
                         wy = 0.5 * (w[b][s0][1] + w[b][s1][1]),
                         wz = 0.5 * (w[b][s0][2] + w[b][s1][2]);
            const double vx = in->vinf[0] + wx, vy = in->vinf[1] + wy, vz = in->vinf[2] + wz;
            const double ex = in->ex[b][e], ey = in->ey[b][e], ez = in->ez[b][e];
            double px = ex, py = ey, pz = ez;
            for (int m = 1; m <= nn; m++) {
                const double zeta = m * dzn, ca = cos(zeta), sa = sin(zeta), tt = zeta / c->omega;
                const double qx = ca * ex + sa * ey + vx * tt, qy = -sa * ex + ca * ey + vy * tt,
                             qz = ez + vz * tt;
                seg_add(S, px, py, pz, qx, qy, qz, ge, wake_core_radius_sq(c, (m - 0.5) * dzn));
                px = qx;
                py = qy;
                pz = qz;
            }
        }
        /* young tip vortex */
        Poly *P = &polys[b];
        build_poly(c, nx[b], ny[b], nz[b], in->ex[b][np], in->ey[b][np], in->ez[b][np], dfar, P);
        for (int k = 0; k < nFast; k++) {
            double g = k == 0 ? gLive[b] : tg[b][k - 1];
            const double age = k == 0 ? 0.5 * phase : phase + (k - 0.5) * c->dpsi;
            /* roll-up: the tip vortex starts at the end of the near wake (age nearAge); a
             * segment straddling it carries the fraction of its age span beyond nearAge
             * (continuous in time as the segment ages) */
            const double a0 = k == 0 ? 0.0 : phase + (k - 1) * c->dpsi;
            const double a1 = k == 0 ? phase : phase + k * c->dpsi;
            g *= a1 <= c->nearAge ? 0.0 : fmin((a1 - c->nearAge) / (a1 - a0), 1.0);
            if (g == 0.0) continue; /* not yet rolled up: no segment */
            seg_add(S, P->x[k], P->y[k], P->z[k], P->x[k + 1], P->y[k + 1], P->z[k + 1], g,
                    wake_core_radius_sq(c, age));
        }
        S->boundStart[b] = S->n;
        for (int s = 0; s < np; s++)
            seg_add(S, in->ex[b][s], in->ey[b][s], in->ez[b][s], in->ex[b][s + 1],
                    in->ey[b][s + 1], in->ez[b][s + 1], in->gamma[b][s], c->rcBoundSq);
        S->blockEnd[b] = S->n;
    }
    if (blocksOnly) return; /* the blades' own near fields only (total_induced) */
    for (int b = 0; b < c->nb; b++) {
        const Poly *P = &polys[b];
        for (int k = nFast; k < nTip; k++) {
            const int kn = k - 1 < N - 1 ? k - 1 : N - 2; /* node segment index */
            seg_add(S, P->x[k], P->y[k], P->z[k], P->x[k + 1], P->y[k + 1], P->z[k + 1],
                    tg[b][kn], wake_core_radius_sq(c, phase + (k - 0.5) * c->dpsi));
        }
    }
    /* far inboard sheet: beyond the near wake the trailed sheet is lumped into WK_FAR_TRAILERS
     * prescribed trailers at fixed radii, from the means g_i of the circulation over equal
     * bins of points: g_{i-1} - g_i at the inner edge of bin i (g_{-1} = 0) and, at the middle
     * of the last bin, g_last - tipStrength Gamma_peak, so each blade's wake trails no net
     * circulation with its tip vortex (Kelvin) and nothing jumps when the peak moves;
     * convected by the free stream plus the bin's mean induced velocity and contracting with the
     * blade's tip vortex; segments of the wake step over the first half turn, then of about
     * 45 deg, a diffuse core (0.1 R) */
    for (int b = 0; b < c->nb; b++) {
        const int nbin = WK_FAR_TRAILERS - 1;
        double gb[WK_FAR_TRAILERS], wb[WK_FAR_TRAILERS][3], tr[WK_FAR_TRAILERS][3];
        /* bins of equal radial extent from the root edge to the tip: the means of the
         * circulation and of the induced velocity are overlap-weighted integrals over the
         * segments, so the trailers' radii and strengths do not depend on the station layout */
        double re[WK_MAX_PTS + 1];
        for (int e = 0; e <= np; e++) re[e] = hypot(in->ex[b][e], in->ey[b][e]);
        const double r0 = re[0], r1 = re[np];
        for (int i = 0; i < nbin; i++) {
            const double lo = r0 + (r1 - r0) * i / nbin, hi = r0 + (r1 - r0) * (i + 1) / nbin;
            double sw = 0.0;
            gb[i] = 0.0;
            wb[i][0] = wb[i][1] = wb[i][2] = 0.0;
            for (int s = 0; s < np; s++) {
                const double ov = fmin(hi, re[s + 1]) - fmax(lo, re[s]);
                if (ov <= 0.0) continue;
                sw += ov;
                gb[i] += ov * in->gamma[b][s];
                for (int d = 0; d < 3; d++) wb[i][d] += ov * w[b][s][d];
            }
            if (sw > 0.0) {
                gb[i] /= sw;
                for (int d = 0; d < 3; d++) wb[i][d] /= sw;
            }
            edge_point(in, b, np, re, lo, tr[i]);
        }
        edge_point(in, b, np, re, r0 + (r1 - r0) * (nbin - 0.5) / nbin, tr[nbin]);
        wb[nbin][0] = wb[nbin - 1][0];
        wb[nbin][1] = wb[nbin - 1][1];
        wb[nbin][2] = wb[nbin - 1][2];
        const double gpk = c->tipStrength * wake_peak_circulation(c, in, b, NULL);
        double gt[WK_FAR_TRAILERS];
        for (int i = 0; i < nbin; i++) gt[i] = (i > 0 ? gb[i - 1] : 0.0) - gb[i];
        gt[nbin] = gb[nbin - 1] - gpk;
        const double rc2 = c->rc0sq + 0.01 * c->refLength * c->refLength;
        int stride = (int)lround(WK_PI / 4.0 / c->dpsi);
        if (stride < 1) stride = 1;
        /* the first WK_FAR_FINE_TURNS beyond the near wake, where the sheet passes under the
         * disk, in segments of the wake step (a 45 deg chord of the helix cuts 7.6 % of its
         * radius inside it, more than a station spacing at the outer trailer) */
        int nFine = (int)lround(WK_FAR_FINE_TURNS * 2.0 * WK_PI / c->dpsi);
        if (nFine > nTip - nn) nFine = nTip - nn;
        const int nseg = nFine + (nTip - nn - nFine) / stride;
        const double rtip = fmax(hypot(in->ex[b][np], in->ey[b][np]), 1e-9);
        for (int t = 0; t <= nbin; t++) {
            const double vx = in->vinf[0] + wb[t][0], vy = in->vinf[1] + wb[t][1],
                         vz = in->vinf[2] + wb[t][2];
            const double ex = tr[t][0], ey = tr[t][1], ez = tr[t][2];
            double px = 0, py = 0, pz = 0;
            for (int k = 0; k <= nseg; k++) {
                const int ka = k <= nFine ? k : nFine + (k - nFine) * stride;
                const double zeta = c->nearAge + ka * c->dpsi, ca = cos(zeta), sa = sin(zeta);
                const double tt = zeta / c->omega;
                /* the sheet contracts with the wake: its radius scaled like the blade's own tip
                 * vortex at that age (distance from the hub carried along by the far-wake
                 * drift, over the tip radius); without it the accurately placed outer trailer
                 * runs into the contracting tip vortex in hover */
                int j = (int)lround((zeta - phase) / c->dpsi);
                j = j < 0 ? 0 : (j > N - 1 ? N - 1 : j);
                const double ta = (phase + j * c->dpsi) / c->omega;
                const double hx = nx[b][j] - dfar[0] / trev * ta, hy = ny[b][j] - dfar[1] / trev * ta;
                const double rho = fmin(fmax(hypot(hx, hy) / rtip, 0.5), 1.2);
                const double qx = rho * (ca * ex + sa * ey) + vx * tt,
                             qy = rho * (-sa * ex + ca * ey) + vy * tt, qz = ez + vz * tt;
                if (k > 0) seg_add(S, px, py, pz, qx, qy, qz, gt[t], rc2);
                px = qx;
                py = qy;
                pz = qz;
            }
        }
    }
}

/* velocity at nt targets from the segments [j0, j1) (accumulated) */
static void eval_range(const Segs *S, int j0, int j1, int nt, const double *x, const double *y,
                       const double *z, double *u, double *v, double *w)
{
    if (j1 <= j0) return;
    wake_segments_velocity(nt, x, y, z, j1 - j0, S->ax + j0, S->ay + j0, S->az + j0, S->bx + j0,
                           S->by + j0, S->bz + j0, S->g + j0, S->rc2 + j0, u, v, w);
}

/* single-precision copy of the segments (8 arrays of S->cap) into fa */
static void segs_to_float(const Segs *S, float *fa)
{
    const int cap = S->cap;
    for (int j = 0; j < S->n; j++) {
        fa[j] = (float)S->ax[j];
        fa[cap + j] = (float)S->ay[j];
        fa[2 * cap + j] = (float)S->az[j];
        fa[3 * cap + j] = (float)S->bx[j];
        fa[4 * cap + j] = (float)S->by[j];
        fa[5 * cap + j] = (float)S->bz[j];
        fa[6 * cap + j] = (float)S->g[j];
        fa[7 * cap + j] = (float)S->rc2[j];
    }
}

/* velocity (single precision, accumulated) at nt targets from the segments [j0, j1) of the
 * float copy fa (arrays of length cap) */
static void eval_range_f(const float *fa, int cap, int j0, int j1, int nt, const float *x,
                         const float *y, const float *z, float *u, float *v, float *w)
{
    if (j1 <= j0) return;
    wake_segments_velocity_f(nt, x, y, z, j1 - j0, fa + j0, fa + cap + j0, fa + 2 * cap + j0,
                             fa + 3 * cap + j0, fa + 4 * cap + j0, fa + 5 * cap + j0,
                             fa + 6 * cap + j0, fa + 7 * cap + j0, u, v, w);
}

/* the slow part at the points of every blade: everything but the blade's own block (single
 * precision: fa is the float copy of S) */
static void eval_slow(const WakeConfig *c, const WakeInputs *in, const Segs *S, const float *fa,
                      double (*out)[WK_MAX_PTS][3])
{
    float x[WK_MAX_PTS], y[WK_MAX_PTS], z[WK_MAX_PTS], u[WK_MAX_PTS], v[WK_MAX_PTS],
        w[WK_MAX_PTS];
    for (int b = 0; b < c->nb; b++) {
        for (int s = 0; s < c->nPts; s++) {
            x[s] = (float)in->px[b][s];
            y[s] = (float)in->py[b][s];
            z[s] = (float)in->pz[b][s];
            u[s] = v[s] = w[s] = 0.0f;
        }
        eval_range_f(fa, S->cap, 0, S->blockStart[b], c->nPts, x, y, z, u, v, w);
        eval_range_f(fa, S->cap, S->blockEnd[b], S->n, c->nPts, x, y, z, u, v, w);
        for (int s = 0; s < c->nPts; s++) {
            out[b][s][0] = (double)u[s];
            out[b][s][1] = (double)v[s];
            out[b][s][2] = (double)w[s];
        }
    }
}

/*
 * Disk probe: the induced velocity normal to the hub plane, area-weighted (r dr) mean over
 * diskLines radial lines in every gap between neighbouring blades (at (k + 1/2)/diskLines of
 * the gap behind each blade, on the blade's station radii, the height interpolated between the
 * two blades' lifting lines), from all sources.  Momentum theory's inflow is this disk mean
 * (the flow through the disk), not the lifting-line value at the blades, which also carries
 * the blades' own trailed wake (the finite-blade tip loss).  Returns 0 (no memory: 0 m/s).
 */
static double disk_probe(const WakeConfig *c, const WakeInputs *in, const Segs *S)
{
    const int L = c->diskLines, np = c->nPts, n = c->nb * L * np;
    double *m = (double *)calloc(7 * (size_t)n, sizeof(double));
    if (!m) return 0.0;
    double *x = m, *y = m + n, *z = m + 2 * n, *u = m + 3 * n, *v = m + 4 * n, *w = m + 5 * n,
           *wt = m + 6 * n;
    const double gap = 2.0 * WK_PI / c->nb;
    int i = 0;
    for (int b = 0; b < c->nb; b++) {
        const int bb = (b + c->nb - 1) % c->nb; /* the blade behind b */
        for (int k = 0; k < L; k++) {
            const double f = (k + 0.5) / L, a = -f * gap, ca = cos(a), sa = sin(a);
            for (int s = 0; s < np; s++, i++) {
                x[i] = ca * in->px[b][s] - sa * in->py[b][s];
                y[i] = sa * in->px[b][s] + ca * in->py[b][s];
                z[i] = (1.0 - f) * in->pz[b][s] + f * in->pz[bb][s];
                const double r = hypot(in->px[b][s], in->py[b][s]);
                const double dr = hypot(in->ex[b][s + 1] - in->ex[b][s], in->ey[b][s + 1] - in->ey[b][s]);
                wt[i] = r * dr;
            }
        }
    }
    eval_range(S, 0, S->n, n, x, y, z, u, v, w);
    double sw = 0.0, s0 = 0.0;
    for (int j = 0; j < n; j++) {
        sw += wt[j] * w[j];
        s0 += wt[j];
    }
    free(m);
    return s0 > 0.0 ? sw / s0 : 0.0;
}

/* the blades turned by angle a about z (positions; circulations unchanged) */
static void rotate_inputs(const WakeConfig *c, const WakeInputs *in, double a, WakeInputs *out)
{
    *out = *in;
    const double ca = cos(a), sa = sin(a);
    for (int b = 0; b < c->nb; b++) {
        for (int s = 0; s < c->nPts; s++) {
            out->px[b][s] = ca * in->px[b][s] - sa * in->py[b][s];
            out->py[b][s] = sa * in->px[b][s] + ca * in->py[b][s];
        }
        for (int e = 0; e <= c->nPts; e++) {
            out->ex[b][e] = ca * in->ex[b][e] - sa * in->ey[b][e];
            out->ey[b][e] = sa * in->ex[b][e] + ca * in->ey[b][e];
        }
    }
}

typedef struct {
    Segs S;
    Poly polys[WK_MAX_BLADES];
    double *polyMem;
    /* node targets (all blades, contiguous) and velocities */
    double *x, *y, *z, *u, *v, *w;
    double (*px)[WK_MAX_NODES], (*py)[WK_MAX_NODES], (*pz)[WK_MAX_NODES];
    float *fmem; /* single-precision copies for the node marching: 8 x segments, 6 x nodes */
} Scratch;

/* full: everything a wake step needs; otherwise only what the blades' own near fields need
 * (total_induced between wake steps: the block segments and the polylines; a tenth of the
 * memory, which calloc zeroes at every rotor step) */
static int scratch_alloc(const WakeConfig *c, Scratch *K, int full)
{
    memset(K, 0, sizeof(*K));
    if (segs_alloc(&K->S, segs_capacity(c, full))) return 1;
    const int pn = c->nNodes + c->nFar + 2;
    const int nt = full ? c->nb * c->nNodes : 0;
    K->polyMem = (double *)calloc((size_t)(3 * pn * c->nb + 6 * nt +
                                           (full ? 3 * WK_MAX_BLADES * WK_MAX_NODES : 0)),
                                  sizeof(double));
    if (!K->polyMem) {
        segs_free(&K->S);
        return 1;
    }
    double *m = K->polyMem;
    for (int b = 0; b < c->nb; b++) {
        K->polys[b].x = m;
        K->polys[b].y = m + pn;
        K->polys[b].z = m + 2 * pn;
        m += 3 * pn;
    }
    K->x = m;
    K->y = m + nt;
    K->z = m + 2 * nt;
    K->u = m + 3 * nt;
    K->v = m + 4 * nt;
    K->w = m + 5 * nt;
    m += 6 * nt;
    K->px = (double (*)[WK_MAX_NODES])m;
    K->py = (double (*)[WK_MAX_NODES])(m + WK_MAX_BLADES * WK_MAX_NODES);
    K->pz = (double (*)[WK_MAX_NODES])(m + 2 * WK_MAX_BLADES * WK_MAX_NODES);
    if (!full) return 0;
    K->fmem = (float *)calloc((size_t)(8 * K->S.cap + 6 * nt), sizeof(float));
    if (!K->fmem) {
        segs_free(&K->S);
        free(K->polyMem);
        return 1;
    }
    return 0;
}

static void scratch_free(Scratch *K)
{
    segs_free(&K->S);
    free(K->polyMem);
    free(K->fmem);
}

/* velocities (free stream + induced) at the nodes (nx..) from the sources in K->S */
static void node_velocities(const WakeConfig *c, const WakeInputs *in,
                            const double (*nx)[WK_MAX_NODES], const double (*ny)[WK_MAX_NODES],
                            const double (*nz)[WK_MAX_NODES], Scratch *K)
{
    const int N = c->nNodes, nt = c->nb * N;
    for (int b = 0; b < c->nb; b++)
        for (int k = 0; k < N; k++) {
            K->x[b * N + k] = nx[b][k];
            K->y[b * N + k] = ny[b][k];
            K->z[b * N + k] = nz[b][k];
        }
    /* single precision (wake_segments_velocity_f): segments and nodes copied, the induced
     * velocity accumulated in float and added to the free stream in double */
    const int cap = K->S.cap;
    float *fa = K->fmem, *fs = K->fmem + 8 * cap;
    segs_to_float(&K->S, fa);
    for (int i = 0; i < nt; i++) {
        fs[i] = (float)K->x[i];
        fs[nt + i] = (float)K->y[i];
        fs[2 * nt + i] = (float)K->z[i];
        fs[3 * nt + i] = fs[4 * nt + i] = fs[5 * nt + i] = 0.0f;
    }
    eval_range_f(fa, cap, 0, K->S.n, nt, fs, fs + nt, fs + 2 * nt, fs + 3 * nt, fs + 4 * nt,
                 fs + 5 * nt);
    for (int i = 0; i < nt; i++) {
        K->u[i] = in->vinf[0] + (double)fs[3 * nt + i];
        K->v[i] = in->vinf[1] + (double)fs[4 * nt + i];
        K->w[i] = in->vinf[2] + (double)fs[5 * nt + i];
    }
}

static void live_strengths(const WakeConfig *c, const WakeInputs *in, double *g)
{
    for (int b = 0; b < c->nb; b++) g[b] = c->tipStrength * wake_peak_circulation(c, in, b, NULL);
}

/* slow parts at the present step (A) and predicted for the next (B); the nodes of the
 * prediction move on by their velocities (vt*), the blades turn by dpsi */
static void slow_parts(WakeState *ws, const WakeConfig *c, const WakeInputs *in, Scratch *K)
{
    double gl[WK_MAX_BLADES] = {0};
    live_strengths(c, in, gl);
    build_sources(c, in, (const double (*)[WK_MAX_NODES])ws->tx,
                  (const double (*)[WK_MAX_NODES])ws->ty, (const double (*)[WK_MAX_NODES])ws->tz,
                  (const double (*)[WK_MAX_NODES])ws->tg, (const double (*)[WK_MAX_PTS][3])ws->w,
                  0.0, gl, 0, K->polys, &K->S);
    segs_to_float(&K->S, K->fmem);
    eval_slow(c, in, &K->S, K->fmem, ws->wA);
    ws->diskW = c->diskLines > 0 ? disk_probe(c, in, &K->S) : 0.0;
    const double dt = c->dpsi / c->omega;
    for (int b = 0; b < c->nb; b++)
        for (int k = 0; k < c->nNodes; k++) {
            K->px[b][k] = ws->tx[b][k] + dt * ws->vtx[b][k];
            K->py[b][k] = ws->ty[b][k] + dt * ws->vty[b][k];
            K->pz[b][k] = ws->tz[b][k] + dt * ws->vtz[b][k];
        }
    WakeInputs nxt;
    rotate_inputs(c, in, c->dpsi, &nxt);
    build_sources(c, &nxt, (const double (*)[WK_MAX_NODES])K->px,
                  (const double (*)[WK_MAX_NODES])K->py, (const double (*)[WK_MAX_NODES])K->pz,
                  (const double (*)[WK_MAX_NODES])ws->tg, (const double (*)[WK_MAX_PTS][3])ws->w,
                  c->dpsi, gl, 0, K->polys, &K->S);
    segs_to_float(&K->S, K->fmem);
    eval_slow(c, &nxt, &K->S, K->fmem, ws->wB);
}

/* the own near field of every blade at the present instant, plus the interpolated slow part */
static void total_induced(WakeState *ws, const WakeConfig *c, const WakeInputs *in, double t,
                          Scratch *K)
{
    double gl[WK_MAX_BLADES] = {0};
    live_strengths(c, in, gl);
    const double phase = c->omega * (t - ws->tLast);
    build_sources(c, in, (const double (*)[WK_MAX_NODES])ws->tx,
                  (const double (*)[WK_MAX_NODES])ws->ty, (const double (*)[WK_MAX_NODES])ws->tz,
                  (const double (*)[WK_MAX_NODES])ws->tg, (const double (*)[WK_MAX_PTS][3])ws->w,
                  phase, gl, 1, K->polys, &K->S);
    double f = phase / c->dpsi;
    f = f < 0.0 ? 0.0 : (f > 1.0 ? 1.0 : f);
    double u[WK_MAX_PTS], v[WK_MAX_PTS], w[WK_MAX_PTS];
    for (int b = 0; b < c->nb; b++) {
        for (int s = 0; s < c->nPts; s++) {
            u[s] = (1.0 - f) * ws->wA[b][s][0] + f * ws->wB[b][s][0];
            v[s] = (1.0 - f) * ws->wA[b][s][1] + f * ws->wB[b][s][1];
            w[s] = (1.0 - f) * ws->wA[b][s][2] + f * ws->wB[b][s][2];
        }
        eval_range(&K->S, K->S.blockStart[b], K->S.boundStart[b], c->nPts, in->px[b], in->py[b],
                   in->pz[b], u, v, w);
        for (int s = 0; s < c->nPts; s++) {
            ws->w[b][s][0] = u[s];
            ws->w[b][s][1] = v[s];
            ws->w[b][s][2] = w[s];
        }
    }
}

/* 1-2-1 smoothing along the span (end values repeated) */
static void smooth_span(const WakeConfig *c, const double *g, double *out)
{
    const int n = c->nPts;
    for (int s = 0; s < n; s++) {
        const double gl = g[s > 0 ? s - 1 : 0], gr = g[s < n - 1 ? s + 1 : n - 1];
        out[s] = WK_SMOOTH * 0.25 * (gl + gr) + (1.0 - 0.5 * WK_SMOOTH) * g[s];
    }
}

void wake_init(WakeState *ws, const WakeConfig *c, const WakeInputs *in, double vi,
               double gamma0, double t)
{
    memset(ws, 0, sizeof(*ws));
    const int np = c->nPts;
    for (int b = 0; b < c->nb; b++) {
        const double ex = in->ex[b][np], ey = in->ey[b][np], ez = in->ez[b][np];
        for (int k = 0; k < c->nNodes; k++) {
            const double zeta = k * c->dpsi, ca = cos(zeta), sa = sin(zeta), tt = zeta / c->omega;
            ws->tx[b][k] = ca * ex + sa * ey + in->vinf[0] * tt;
            ws->ty[b][k] = -sa * ex + ca * ey + in->vinf[1] * tt;
            ws->tz[b][k] = ez + (in->vinf[2] - vi) * tt;
            ws->tg[b][k] = gamma0;
            ws->vtx[b][k] = in->vinf[0];
            ws->vty[b][k] = in->vinf[1];
            ws->vtz[b][k] = in->vinf[2] - vi;
        }
        for (int s = 0; s < np; s++) ws->w[b][s][2] = -vi;
    }
    ws->last = *in;
    ws->tLast = t;
    ws->tCall = t;
    for (int b = 0; b < c->nb; b++) smooth_span(c, in->gamma[b], ws->gf[b]);
    for (int b = 0; b < c->nb; b++)
        for (int s = 0; s < np; s++) ws->last.gamma[b][s] = ws->gf[b][s];
    in = &ws->last;
    Scratch K;
    if (scratch_alloc(c, &K, 1)) return; /* w stays the uniform guess */
    slow_parts(ws, c, in, &K);
    total_induced(ws, c, in, t, &K);
    scratch_free(&K);
}

static int finite_bounded(double x, double lim) { return isfinite(x) && fabs(x) <= lim; }

/* the inputs with the filtered circulation: gf <- gf + a (smoothed gamma - gf) */
static void filter_circulation(WakeState *ws, const WakeConfig *c, const WakeInputs *in, double t,
                               WakeInputs *out)
{
    *out = *in;
    const double a = c->gammaTau > 0.0 ? 1.0 - exp(-fmax(t - ws->tCall, 0.0) / c->gammaTau) : 1.0;
    for (int b = 0; b < c->nb; b++) {
        double sm[WK_MAX_PTS];
        smooth_span(c, in->gamma[b], sm);
        for (int s = 0; s < c->nPts; s++) {
            ws->gf[b][s] += a * (sm[s] - ws->gf[b][s]);
            out->gamma[b][s] = ws->gf[b][s];
        }
    }
    ws->tCall = t;
}

int wake_update(WakeState *ws, const WakeConfig *c, const WakeInputs *inRaw, double t)
{
    static_assert(sizeof(WakeInputs) < 65536, "WakeInputs is copied on the stack");
    WakeInputs inF;
    filter_circulation(ws, c, inRaw, t, &inF);
    const WakeInputs *in = &inF;
    const double dtN = c->dpsi / c->omega;
    Scratch K;
    const int stepNow = t - ws->tLast >= dtN * (1.0 - 1e-9);
    if (scratch_alloc(c, &K, stepNow)) return 2;
    int rc = 0;
    if (stepNow) {
        const double dt = t - ws->tLast;
        const int N = c->nNodes, nt = c->nb * N;
        double gPrev[WK_MAX_BLADES], gNow[WK_MAX_BLADES];
        live_strengths(c, &ws->last, gPrev);
        live_strengths(c, in, gNow);
        /* predictor: the field at the last step (node 0 at the tip, no live segment) */
        build_sources(c, &ws->last, (const double (*)[WK_MAX_NODES])ws->tx,
                      (const double (*)[WK_MAX_NODES])ws->ty,
                      (const double (*)[WK_MAX_NODES])ws->tz,
                      (const double (*)[WK_MAX_NODES])ws->tg,
                      (const double (*)[WK_MAX_PTS][3])ws->w, 0.0, gPrev, 0, K.polys, &K.S);
        node_velocities(c, &ws->last, (const double (*)[WK_MAX_NODES])ws->tx,
                        (const double (*)[WK_MAX_NODES])ws->ty,
                        (const double (*)[WK_MAX_NODES])ws->tz, &K);
        double *V0 = (double *)calloc(3 * (size_t)nt, sizeof(double));
        if (!V0) {
            scratch_free(&K);
            return 2;
        }
        for (int b = 0; b < c->nb; b++)
            for (int k = 0; k < N; k++) {
                const int i = b * N + k;
                V0[3 * i] = K.u[i];
                V0[3 * i + 1] = K.v[i];
                V0[3 * i + 2] = K.w[i];
                K.px[b][k] = ws->tx[b][k] + dt * K.u[i];
                K.py[b][k] = ws->ty[b][k] + dt * K.v[i];
                K.pz[b][k] = ws->tz[b][k] + dt * K.w[i];
            }
        /* corrector: the field at t with the predicted nodes and the present blades */
        build_sources(c, in, (const double (*)[WK_MAX_NODES])K.px,
                      (const double (*)[WK_MAX_NODES])K.py, (const double (*)[WK_MAX_NODES])K.pz,
                      (const double (*)[WK_MAX_NODES])ws->tg,
                      (const double (*)[WK_MAX_PTS][3])ws->w, c->omega * dt, gNow, 0, K.polys,
                      &K.S);
        node_velocities(c, in, (const double (*)[WK_MAX_NODES])K.px,
                        (const double (*)[WK_MAX_NODES])K.py,
                        (const double (*)[WK_MAX_NODES])K.pz, &K);
        const double vlim = 10.0 * c->refSpeed, xlim = 200.0 * c->refLength;
        double vmax = 0.0;
        for (int b = 0; b < c->nb; b++) {
            /* trapezoidal update averaged with the older neighbour (the four-point velocity
             * average of Bhagwat & Leishman's PC2B: (psi, zeta), (psi, zeta + dzeta) at both
             * time levels; damps the node-to-node sawtooth), then every node moves one age
             * step down the vortex */
            for (int k = N - 1; k >= 1; k--) {
                const int i = b * N + k - 1, i2 = k < N - 1 ? i + 1 : i;
                const double hx = 0.25 * (V0[3 * i] + K.u[i] + V0[3 * i2] + K.u[i2]);
                const double hy = 0.25 * (V0[3 * i + 1] + K.v[i] + V0[3 * i2 + 1] + K.v[i2]);
                const double hz = 0.25 * (V0[3 * i + 2] + K.w[i] + V0[3 * i2 + 2] + K.w[i2]);
                ws->tx[b][k] = ws->tx[b][k - 1] + dt * hx;
                ws->ty[b][k] = ws->ty[b][k - 1] + dt * hy;
                ws->tz[b][k] = ws->tz[b][k - 1] + dt * hz;
                ws->vtx[b][k] = K.u[i];
                ws->vty[b][k] = K.v[i];
                ws->vtz[b][k] = K.w[i];
                ws->tg[b][k] = ws->tg[b][k - 1];
                const double sp = sqrt(K.u[i] * K.u[i] + K.v[i] * K.v[i] + K.w[i] * K.w[i]);
                vmax = fmax(vmax, sp);
                if (!finite_bounded(sp, vlim) || !finite_bounded(ws->tx[b][k], xlim) ||
                    !finite_bounded(ws->ty[b][k], xlim) || !finite_bounded(ws->tz[b][k], xlim))
                    rc = 1;
            }
            const int np = c->nPts;
            ws->tx[b][0] = in->ex[b][np];
            ws->ty[b][0] = in->ey[b][np];
            ws->tz[b][0] = in->ez[b][np];
            ws->vtx[b][0] = K.u[b * N];
            ws->vty[b][0] = K.v[b * N];
            ws->vtz[b][0] = K.w[b * N];
            ws->tg[b][0] = 0.5 * (gPrev[b] + gNow[b]);
        }
        free(V0);
        ws->maxSpeed = vmax;
        ws->last = *in;
        ws->tLast = t;
        ws->steps++;
        if (rc == 0) slow_parts(ws, c, in, &K);
    }
    if (rc == 0) {
        total_induced(ws, c, in, t, &K);
        for (int b = 0; b < c->nb && rc == 0; b++)
            for (int s = 0; s < c->nPts; s++)
                for (int d = 0; d < 3; d++)
                    if (!finite_bounded(ws->w[b][s][d], 10.0 * c->refSpeed)) rc = 1;
    }
    scratch_free(&K);
    return rc;
}
