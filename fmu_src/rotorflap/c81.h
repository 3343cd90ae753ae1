/*
 * c81.h -- C81 airfoil tables (Cl, Cd, Cm over angle of attack and Mach) with
 * the flap deflection as a third dimension (one C81 block per delta_f) and
 * hinge-moment Ch tables.  Bilinear in (alpha, Mach), linear in delta_f,
 * clamped at the edges (the look-up reports that it clamped).
 */
#ifndef C81_H
#define C81_H

#include <stddef.h>

#define C81_MAX_ALPHA 128
#define C81_MAX_MACH 16
#define C81_MAX_DELTA 9

typedef struct {
    int nAlpha, nMach;
    double alpha[C81_MAX_ALPHA]; /* rad, ascending */
    double mach[C81_MAX_MACH];   /* ascending */
    double v[C81_MAX_ALPHA][C81_MAX_MACH];
} C81Grid;

typedef struct {
    int nDelta;
    double delta[C81_MAX_DELTA]; /* rad, ascending; nDelta = 1 for an airfoil without flap */
    C81Grid cl[C81_MAX_DELTA], cd[C81_MAX_DELTA], cm[C81_MAX_DELTA], ch[C81_MAX_DELTA];
    int hasCh;
} C81Table;

/* Reads a C81 file set (format documented in docs/C81.md).  Returns 0 or
 * nonzero with err naming file, line and what is wrong. */
int c81_read(const char *path, C81Table *t, char *err, size_t errlen);

typedef struct { double cl, cd, cm, ch; int clamped; } C81Coeffs;

void c81_lookup(const C81Table *t, double alpha, double mach, double delta, C81Coeffs *out);

#endif
