/*
 * flap_dyn.h -- inertial coupling of a sectionally rigid trailing-edge flap
 * with the elastic blade (the paper's eqs. 7-15, re-derived in
 * tools/derive_flap.py from the flap kinetic energy in the rotating frame).
 *
 * Section kinematic vector (per unit span, at radius x):
 *   Q = (u, v, w, v', w', phi, delta_f)       indices FQ_U .. FQ_D
 * Flap geometry: hinge at distance d aft of the elastic axis (d > 0 aft);
 * a flap mass point at distance y_f aft of the hinge (y_f < 0 on the
 * overhang) sits at chordwise eta = -(d + y_f cos delta_f) and normal
 * zeta = -y_f sin delta_f in the section frame (eta toward the leading
 * edge, zeta up); delta_f > 0 is trailing edge down.  Per unit span:
 *   s_f = int y_f dm  (first moment, kg m/m),  i_f = int y_f^2 dm (kg m2/m).
 * The blade's own sectional properties already contain the flap at
 * delta_f = 0, so only the increment Delta L = L_f(Q, delta_f) - L_f(Q, 0)
 * enters: every term below involves delta_f.
 *
 * The incremental Lagrangian, to second order in Q (pitch theta = theta0 +
 * twist kept exact, precone beta_p exact), is
 *   Delta L = 1/2 Qdot^T M Qdot + Qdot^T G Q - 1/2 Q^T K Q + F^T Q
 * with M, K symmetric.  The equations of motion contribute
  *   M Qddot + (G - G^T) Qdot + K Q = F        (rows = generalized coordinates)
 * to the blade (rows 0..5, through the mode shapes) and to the flap (row 6).
 */
#ifndef FLAP_DYN_H
#define FLAP_DYN_H

enum { FQ_U = 0, FQ_V, FQ_W, FQ_V1, FQ_W1, FQ_PHI, FQ_D, FQ_N };

typedef struct {
    double M[FQ_N][FQ_N];
    double G[FQ_N][FQ_N];
    double K[FQ_N][FQ_N];
    double F[FQ_N];
} FlapSectionMatrices;

/* x: radius (m); theta: total pitch at x (rad); precone (rad); d: hinge aft
 * of elastic axis (m); s_f, i_f per unit span; omega (rad/s). */
void flap_section_matrices(double x, double theta, double precone, double d, double s_f,
                           double i_f, double omega, FlapSectionMatrices *out);

/* The same entries of the flap row and column (FQ_D) and F[FQ_D], the only nonzero ones,
 * without clearing the rest of *out (left as it is): for the loads, which read only those. */
void flap_section_coupling(double x, double theta, double precone, double d, double s_f,
                           double i_f, double omega, FlapSectionMatrices *out);

/* The flap's coupling into the blade-normal (w) row alone, for the vertical hub force:
 * m = M[FQ_W][FQ_D], g = G[FQ_W][FQ_D] - G[FQ_D][FQ_W], k = K[FQ_W][FQ_D] of
 * flap_section_matrices at the same arguments (they do not depend on x, d, i_f), the same
 * bits, from one sine and cosine of theta. */
void flap_vertical_coupling(double theta, double precone, double s_f, double omega, double *m,
                            double *g, double *k);

#endif
