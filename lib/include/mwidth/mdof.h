/* SPDX-License-Identifier: BSD-3-Clause */
/* mdof.h: the M-Width loop of an n-DOF device (n <= 6 joints, m <= 6 Cartesian
 * axes) linearised at one configuration q (the multi-DOF extension named as
 * future work in Sec. VIII of the M-Width paper). At q:
 *   joint plant     (M + J^T Me J) q'' + (B + J^T Be J) q' + J^T Ke J q = tau
 *   law (eq. 4)     tau = -J^T M_v (D H z^-k)(x_q),  x_q = J q_q,  M_v = mu P
 * M(q) the joint mass matrix, B the joint damping, J(q) the m x n Jacobian,
 * Me, Be, Ke a Cartesian environment, P a symmetric direction matrix (the
 * identity by mw_mdof_init) and mu [kg] the scalar swept by the analyses. The
 * filter H and the delay k are the 1-DOF loop's (mw_loop), the same value on
 * every Cartesian channel. With Pj = J^T P J the loop is det(I + mu Lj(z)) with
 *   Lj(z) = H(z) z^-k G(z) D(z) Pj,    G(z) the exact ZOH of the joint plant,
 * so mu is critical where an eigenvalue of Lj(e^{jwT}) is real, mu = -1/lambda
 * (eq. 21 for each characteristic locus).
 * Units: joint coordinates are SI for their kind (rad for revolute, m for
 * prismatic): M [kg m^2 or kg], B [N m s/rad or N s/m], c [N m or N], delta
 * [rad or m per count]; J [m/rad or 1]; Me [kg], Be [N s/m], Ke [N/m]; mu [kg];
 * T [s], w [rad/s]. Matrices are row-major. */
#ifndef MWIDTH_MDOF_H
#define MWIDTH_MDOF_H

#include "mwidth/errors.h"
#include "mwidth/device.h"
#include "mwidth/stability.h"
#include "mwidth/passivity.h"
#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#define MW_MDOF_MAX 6   /* joints and Cartesian axes */

typedef struct mw_mdof_model {
    int    n;                    /* joints, 1..MW_MDOF_MAX */
    int    m;                    /* Cartesian axes, 1..MW_MDOF_MAX */
    double M[36];                /* joint mass matrix M(q), n x n, symmetric positive definite */
    double B[36];                /* joint damping, n x n, symmetric positive semidefinite */
    double c[6];                 /* Coulomb friction per joint (n) */
    double delta[6];             /* encoder resolution per joint (n), > 0 */
    double J[36];                /* Jacobian dx/dq at q, m x n */
    double Me[36], Be[36], Ke[36]; /* Cartesian environment, m x m each, symmetric PSD */
    double P[36];                /* direction matrix of M_v = mu P, m x m symmetric */
} mw_mdof_model;

/** Zeroes a model of n joints and m axes and sets P = I (M_v = mu I).
 * @param model  receives the model (caller memory)
 * @param n      joints, 1..6
 * @param m      Cartesian axes, 1..6
 * @param err    receives the rejected field (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming n or m */
int mw_mdof_init(mw_mdof_model *model, int n, int m, mw_param_error *err);

/** Sets the Cartesian environment to the 1-DOF environment on every axis:
 * Me = me I, Be = be I, Ke = ke I.
 * @param model  the model (caller memory)
 * @param env    me [kg], be [N*s/m], ke [N/m] (caller memory, read only)
 * @param err    receives the rejected field (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL as mw_env_check */
int mw_mdof_env_isotropic(mw_mdof_model *model, const mw_env *env, mw_param_error *err);

/** Checks a model: n, m; M symmetric positive definite; B, Me, Be, Ke
 * symmetric positive semidefinite; P symmetric; delta > 0, c >= 0; all finite.
 * @param model  the model (caller memory, read only)
 * @param err    receives the rejected field (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming the field */
int mw_mdof_check(const mw_mdof_model *model, mw_param_error *err);

/** The stable range of mu [kg] (M_v = mu P) around 0 at this configuration.
 * method MW_BOUNDS_CROSSINGS (and MW_BOUNDS_DEFAULT): the characteristic loci,
 * the eigenvalues of Lj(e^{jwT}) on 4096 log-spaced points of wT in
 * [1e-7, pi), matched point to point, each sign change of Im lambda bisected
 * to 1e-15 relative in w, mu_i = -1/Re lambda_i; plus the real eigenvalues of
 * Lj at z = 1 and z = -1. MW_BOUNDS_POLES: the spectral radius of the
 * closed-loop state matrix (the ZOH plant with the z = 1 modes that D cancels
 * removed, the delay and the filter), bracketed from mu = 0 by steps of 1.25x
 * from 1e-4 mscale and bisected to 1e-15 relative, mscale = tr(Mt)/tr(Pj).
 * |mu| past 1e8 mscale counts as unbounded (+-HUGE_VAL). An open loop that is
 * not strictly stable (an undamped spring direction) gives M_min = M_max = 0.
 * @param model   the model at q (caller memory, read only)
 * @param loop    T [s], filter, delay [samples] (caller memory, read only)
 * @param method  MW_BOUNDS_DEFAULT, MW_BOUNDS_CROSSINGS or MW_BOUNDS_POLES
 * @param out     receives M_min, M_max [kg] and the limiting w [rad/s] (caller memory)
 * @param err     receives the rejected field (caller memory; may be NULL)
 * @return MW_OK; MW_EINVAL naming the field; MW_ERANGE / MW_ENOCONV when the
 *         ZOH overflows or an eigenvalue iteration fails; MW_ENOMEM */
int mw_mdof_stability_bounds(const mw_mdof_model *model, const mw_loop *loop, int method,
                             mw_bounds *out, mw_param_error *err);

/** The spectral radius of the closed-loop state matrix at mu [kg] (< 1 stable).
 * @param model   the model at q (caller memory, read only)
 * @param loop    T [s], filter, delay [samples] (caller memory, read only)
 * @param mu      the scalar of M_v = mu P [kg]
 * @param radius  receives the radius [1] (caller memory)
 * @param dim     receives the state dimension (caller memory; may be NULL)
 * @param err     receives the rejected field (caller memory; may be NULL)
 * @return MW_OK, MW_EINVAL, MW_ERANGE, MW_ENOCONV or MW_ENOMEM */
int mw_mdof_closed_loop_radius(const mw_mdof_model *model, const mw_loop *loop, double mu,
                               double *radius, int *dim, mw_param_error *err);

/** The eigenvalues of the loop matrix Lj(e^{jwT}) [1/kg] at w [rad/s], 0..pi/T.
 * @param model  the model at q (caller memory, read only)
 * @param loop   T [s], filter, delay [samples] (caller memory, read only)
 * @param w      angular frequency [rad/s]
 * @param re     receives Re lambda_i [1/kg] (caller memory, n doubles)
 * @param im     receives Im lambda_i [1/kg] (caller memory, n doubles)
 * @param err    receives the rejected field (caller memory; may be NULL)
 * @return MW_OK, MW_EINVAL, MW_ERANGE or MW_ENOCONV */
int mw_mdof_loop_eigs(const mw_mdof_model *model, const mw_loop *loop, double w, double *re,
                      double *im, mw_param_error *err);

/** The direction of least margin: the Cartesian unit vector u for which the
 * rank-one M_v = mu u u^T has the smallest positive bound (model->P ignored).
 * With Pj = (J^T u)(J^T u)^T the loop is scalar, 1 + mu (J^T u)^T H z^-k G D
 * (J^T u), solved by its crossings; u is searched on a grid of directions
 * (m = 2: 64 angles on the half circle; m = 3: 24 x 48 on the half sphere;
 * m = 1: u = 1; m > 3: the m axes and their pairwise bisectors) and refined
 * by a local pattern search (angle steps halved to 1e-6 rad), both on the
 * scalar loop u^T (H z^-k J G D J^T) u from a table of the Cartesian loop
 * matrix on 512 log-spaced angles and the endpoints, each crossing at its
 * chord's zero of Im; the bounds of the u found are then the crossings method
 * on 4096 points.
 * @param model  the model at q (caller memory, read only)
 * @param loop   T [s], filter, delay [samples] (caller memory, read only)
 * @param u      receives the unit direction [1] (caller memory, m doubles)
 * @param out    receives the bounds of mu for that direction [kg] (caller memory)
 * @param err    receives the rejected field (caller memory; may be NULL)
 * @return as mw_mdof_stability_bounds */
int mw_mdof_weakest_direction(const mw_mdof_model *model, const mw_loop *loop, double *u,
                              mw_bounds *out, mw_param_error *err);

/** Passivity (eq. 11, MIMO): B - mu R(w) Pj >= 0 (positive semidefinite) for
 * all 0 < w <= pi/T, R(w) the right side of eq. 11 per unit mass
 * (mw_passivity_rhs): the Hermitian part of the law's impedance at the joints,
 * Herm{(1 - e^{-jwT}) mu Pj D H z^-k} (T/2)/(1 - cos wT) = mu R(w) Pj since Pj
 * is real symmetric. With lambda_i the eigenvalues of B^-1/2 Pj B^-1/2 and
 * (m_-, m_+) the 1-DOF passive range for b = 1 (mw_passivity_bounds):
 * mu_max = min(m_+ / lambda_i (lambda_i > 0), m_- / lambda_i (lambda_i < 0)),
 * mu_min likewise. Passivity at the joints implies it at the Cartesian port
 * (tau = J^T f). B not positive definite gives the range {0} on each side.
 * Environment terms are not part of it (as in eq. 11, the uncoupled device).
 * @param model  the model at q (caller memory, read only)
 * @param loop   T [s], filter, delay [samples] (caller memory, read only)
 * @param out    receives the passive range of mu [kg] (caller memory)
 * @param err    receives the rejected field (caller memory; may be NULL)
 * @return MW_OK, MW_EINVAL or MW_ENOCONV */
int mw_mdof_passivity_bounds(const mw_mdof_model *model, const mw_loop *loop,
                             mw_passivity *out, mw_param_error *err);

/** Noise (eq. 37 per joint): joint i is noise-free while
 *   (1/2) sum_j |mu Pj_ij| delta_j ||D H||_1 <= c_i,
 * so |mu| <= 2 c_i / (||D H||_1 sum_j |Pj_ij| delta_j); the result is the
 * smallest over the joints and the joint that binds (HUGE_VAL and -1 when no
 * row of Pj is nonzero). ||D H||_1 as mw_noise_free_mass_filter.
 * @param model  the model at q (caller memory, read only)
 * @param loop   T [s], filter, delay [samples] (caller memory, read only)
 * @param mu_max receives the noise-free |mu| [kg] (caller memory)
 * @param joint  receives the binding joint 0..n-1 (caller memory; may be NULL)
 * @param err    receives the rejected field (caller memory; may be NULL)
 * @return MW_OK, MW_EINVAL or MW_ENOCONV */
int mw_mdof_noise_free(const mw_mdof_model *model, const mw_loop *loop, double *mu_max,
                       int *joint, mw_param_error *err);

/* One configuration of a workspace map (mw_mdof_map). */
typedef struct mw_mdof_map_point {
    mw_bounds    stable;       /* stable range of mu [kg] (M_v = mu P), the loci on `points` frequencies */
    mw_passivity passive;      /* passive range of mu [kg] (eq. 11, MIMO; as mw_mdof_passivity_bounds) */
    double noise_free;         /* noise-free |mu| [kg] (eq. 37 per joint), HUGE_VAL if no joint binds */
    int    noise_joint;        /* the joint that binds it, -1 if none */
    double M_min, M_max;       /* the guaranteed range [kg]: stable, passive and noise-free at once */
    double u[MW_MDOF_MAX];     /* unit Cartesian direction (m entries, the rest 0) of the mode that
                                * goes unstable at stable.M_max: the eigenvector v of Lj whose
                                * eigenvalue is -1/M_max there, u the major axis of the ellipse
                                * J v traces, its largest entry positive; all 0 if M_max is unbounded */
} mw_mdof_map_point;

/** The workspace map: for each model (one configuration each, the same loop)
 * the stable, passive and noise-free ranges, their intersection and the
 * unstable mode's direction. stable is mw_mdof_stability_bounds' crossings
 * method on `points` log-spaced frequencies (0: its 4096, the same numbers
 * bit for bit; fewer is faster and may miss a pair of crossings closer than
 * the spacing); passive and noise_free are mw_mdof_passivity_bounds and
 * mw_mdof_noise_free. Runs on the pool of mw_stability_bounds_grid (threads
 * created and joined within the call): threads = 0 one per online CPU, k > 0
 * at most k. Every model is checked before any work (MW_EINVAL, *index the
 * model); a failing element (MW_ENOCONV, MW_ERANGE) is left NaN, the others
 * finished, and the lowest one's code returned with *index.
 * @param models        the configurations (caller memory, count models, read only)
 * @param count         number of models, 0 allowed
 * @param loop          T [s], filter, delay [samples] (caller memory, read only)
 * @param points        frequencies of the loci scan: 0 (4096) or 64..65536
 * @param threads       0: one per online CPU; k in 1..256: at most k
 * @param out           receives one point per model (caller memory, count elements)
 * @param index         receives the element that failed (caller memory; may be NULL)
 * @param threads_used  receives the number of threads that ran (caller memory; may be NULL)
 * @param err           receives the rejected field (caller memory; may be NULL)
 * @return MW_OK; MW_EINVAL naming the field; MW_ENOMEM; or the lowest failing
 *         element's MW_ENOCONV / MW_ERANGE */
int mw_mdof_map(const mw_mdof_model *models, size_t count, const mw_loop *loop, int points,
                int threads, mw_mdof_map_point *out, size_t *index, int *threads_used,
                mw_param_error *err);

/** exp(X) (minus_one = 0) or exp(X) - I (minus_one = 1) of a d x d row-major
 * matrix, d <= 3 * MW_MDOF_MAX: scaling to ||X||_1 <= 1/2 and a degree-18
 * Taylor series, squared back (the minus-one form squares as 2F + F^2).
 * @param X          the matrix [1] (caller memory, d*d doubles, read only)
 * @param d          its order, 1..18
 * @param minus_one  1 for exp(X) - I
 * @param E          receives the result [1] (caller memory, d*d doubles)
 * @return MW_OK, MW_EINVAL (d), or MW_ERANGE when not finite */
int mw_mdof_expm(const double *X, int d, int minus_one, double *E);

#ifdef __cplusplus
}
#endif
#endif
