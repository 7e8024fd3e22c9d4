/* SPDX-License-Identifier: BSD-3-Clause */
/* mdof_sim.h: closed-loop simulation of a nonlinear n-DOF device (n <= 6
 * joints, m <= 6 Cartesian axes) rendering M_v = M I with the n-axis law
 * (law_n.h), the multibody counterpart of simulate.h:
 *     M(q) q'' + C(q, q') q' + B q' + c tanh(q'/v_c)
 *         = -tau(k - delay) - J^T (Ke (fk(q) - x_rest) + Be J q')
 * over each sample [kT, (k+1)T), the torque held (ZOH); at t_k the encoders
 * give q_q = delta floor(q / delta) per joint, and the law steps on
 * x = fk(q_q) with J(q_q): tau = J^T F, F = M H D x per channel.
 * The device comes as a table of functions (mw_mdof_dev): M(q), the
 * Coriolis and centrifugal torque C(q, q') q', J(q) and fk(q), so built-in
 * and user devices plug in alike. Integration: classical RK4, `substeps`
 * steps per sample, fourth order in T/substeps (the energy of a free device
 * without friction is kept to 1e-12 relative over seconds at 1 kHz and 10
 * substeps: tests/test_mdof_sim.py). Coulomb friction is regularised,
 * c_i tanh(q'_i / v_c): exact stick-slip events are not located as in plant.h
 * (one joint's stick does not stop the others); take v_c small against the
 * speeds of interest and substeps so that c_i dt / (v_c M_ii) < 1.
 * The Cartesian environment is a spring Ke and a damper Be at the handle, at
 * rest at x_rest (environment mass is not modelled: add it to the device).
 * Units: joints SI for their kind (rad, rad/s, N m, kg m^2; m, m/s, N, kg for
 * prismatic), Cartesian m, N, kg; T [s]. Matrices row-major.
 * No globals; no allocation (the caller owns every array). */
#ifndef MWIDTH_MDOF_SIM_H
#define MWIDTH_MDOF_SIM_H

#include <stddef.h>
#include "mwidth/errors.h"
#include "mwidth/law.h"
#include "mwidth/law_n.h"

#ifdef __cplusplus
extern "C" {
#endif

#define MW_MDOF_SIM_MAX      6     /* joints and Cartesian axes */
#define MW_MDOF_SIM_MAX_DELAY 64   /* samples */

/* A device: each function returns MW_OK or an MW_E* code (which stops the
 * run); ctx is the device's own parameters, passed back unchanged. */
typedef struct mw_mdof_dev {
    int n, m;                     /* joints, Cartesian axes, 1..MW_MDOF_SIM_MAX */
    const void *ctx;
    /* M(q): the joint mass matrix, n x n symmetric positive definite [kg m^2] */
    int (*mass)(const void *ctx, const double *q, double *M);
    /* h = C(q, q') q': Coriolis and centrifugal torque, n [N m] */
    int (*bias)(const void *ctx, const double *q, const double *qd, double *h);
    /* J(q) = dx/dq, m x n [m/rad] */
    int (*jacobian)(const void *ctx, const double *q, double *J);
    /* x = fk(q), the handle, m [m] */
    int (*fk)(const void *ctx, const double *q, double *x);
} mw_mdof_dev;

/* Built-in devices. All but mw_mdof_phantom lump every body into point masses: a slender link of
 * mass m, length L into m/2 at its two Gauss nodes, L/2 (1 -+ 1/sqrt 3) from
 * one end (its mass, centre and inertia m L^2/12), the handle a point mass,
 * each motor's rotor an inertia on its joint. Then M(q) = sum m_i J_i^T J_i
 * + diag(rotor) and C(q, q') q' = sum m_i J_i^T (J_i' q'), the exact
 * Lagrangian terms of point masses, evaluated with second-order Taylor jets
 * (exact to rounding). These are the lumpings of python/mwidth/mdof_devices.py. */

/* planar 2-link arm: q = (shoulder angle from +x, elbow angle relative to
 * link 1) [rad]; handle at the tip; singular at q2 = 0, pi */
typedef struct mw_mdof_planar2 {
    double l1, l2;         /* link lengths [m] > 0 */
    double m1, m2;         /* link masses [kg] >= 0 */
    double m_handle;       /* tip mass [kg] >= 0 */
    double rotor[2];       /* joint inertias [kg m^2] >= 0 */
} mw_mdof_planar2;

/* five-bar pantograph (Campion, Wang & Hayward 2005 geometry): motors at
 * (0, 0) and (-a5, 0), proximal links a1, a4 at q = (theta1, theta5) [rad],
 * distal links a2, a3 meeting at the handle above the elbows; singular where
 * the distal links align (and out of reach, MW_ERANGE) */
typedef struct mw_mdof_pantograph {
    double a1, a2, a3, a4, a5;      /* lengths [m] > 0 */
    double m_prox, m_dist;          /* each proximal, distal link [kg] >= 0 */
    double m_handle;                /* [kg] >= 0 */
    double rotor;                   /* each motor [kg m^2] >= 0 */
} mw_mdof_pantograph;

/* Phantom Premium 1.5, joints 1-3, kinematics of Cavusoglu, Feygin & Tendick
 * (2002): x = sin q1 (l1 cos q2 + l2 sin q3), y = l2 - l2 cos q3 + l1 sin q2,
 * z = -l1 + cos q1 (l1 cos q2 + l2 sin q3). mw_mdof_phantom: that paper's
 * mass matrix (links a, c, be, df and the base, python/mwidth/mdof_devices.py
 * phantom_3dof() states it), C(q, q') q' from its Christoffel symbols (dM/dq
 * analytic); no gravity (a compensated device). mw_mdof_phantom_lumped: the
 * same kinematics with point masses (phantom_3dof_lumped()). */
typedef struct mw_mdof_phantom {
    double l1, l2, l3;      /* [m] > 0 */
    double ma, mc;          /* [kg] >= 0 */
    double Iaxx, Iayy, Iazz, Icxx, Icyy, Iczz;          /* [kg m^2] >= 0 */
    double Ibexx, Ibeyy, Ibezz, Idfxx, Idfyy, Idfzz;    /* [kg m^2] >= 0 */
    double Ibaseyy;         /* [kg m^2] >= 0 */
    double rotor[3];        /* extra inertia on each joint [kg m^2] >= 0 */
} mw_mdof_phantom;

typedef struct mw_mdof_phantom_lumped {
    double l1, l2;          /* [m] > 0 */
    double m1, m2;          /* the l1 and l2 links [kg] >= 0 */
    double m_handle;        /* [kg] >= 0 */
    double rotor[3];        /* [kg m^2] >= 0 */
} mw_mdof_phantom_lumped;

/** A small arm for tests (no device of mdof_devices.py): l1 = l2 = 0.1 m,
 * m1 = m2 = 0.05 kg, 0.01 kg handle, rotors 1e-5 kg m^2.
 * @param p  receives the parameters (caller memory) */
void mw_mdof_planar2_default(mw_mdof_planar2 *p);
/** Defaults of mdof_devices.pantograph(): a1 = a4 = 0.06, a2 = a3 = 0.08,
 * a5 = 0.04 m; 0.015, 0.010, 0.005 kg; rotor 2e-6 kg m^2.
 * @param p  receives the parameters (caller memory) */
void mw_mdof_pantograph_default(mw_mdof_pantograph *p);
/** The parameters of Cavusoglu et al. (2002), as mdof_devices.phantom_3dof():
 * l1 = 0.215, l2 = 0.170, l3 = 0.0325 m, ma = 0.0202, mc = 0.0249 kg, the
 * paper's inertias; rotor 0.
 * @param p  receives the parameters (caller memory) */
void mw_mdof_phantom_default(mw_mdof_phantom *p);
/** Defaults of mdof_devices.phantom_3dof_lumped(): l1 = l2 = 0.215 m, 0.040,
 * 0.035, 0.010 kg, rotors 5e-4, 3.5e-4, 3.5e-4 kg m^2.
 * @param p  receives the parameters (caller memory) */
void mw_mdof_phantom_lumped_default(mw_mdof_phantom_lumped *p);

/** Fills a device table for the parameters, which it points to (keep p alive).
 * @param dev  receives the table (caller memory)
 * @param p    the parameters (caller memory, read only, referenced)
 * @param err  receives the rejected field (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming the field */
int mw_mdof_dev_planar2(mw_mdof_dev *dev, const mw_mdof_planar2 *p, mw_param_error *err);
/** Fills a device table for the pantograph (the table points to p: keep it alive).
 * @param dev  receives the table (caller memory)
 * @param p    the parameters (caller memory, read only, referenced)
 * @param err  receives the rejected field (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming the field */
int mw_mdof_dev_pantograph(mw_mdof_dev *dev, const mw_mdof_pantograph *p, mw_param_error *err);
/** Fills a device table for the Phantom's first three joints (the table points to p: keep it alive).
 * @param dev  receives the table (caller memory)
 * @param p    the parameters (caller memory, read only, referenced)
 * @param err  receives the rejected field (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming the field */
int mw_mdof_dev_phantom(mw_mdof_dev *dev, const mw_mdof_phantom *p, mw_param_error *err);
/** Fills a device table for the lumped Phantom (the table points to p: keep it alive).
 * @param dev  receives the table (caller memory)
 * @param p    the parameters (caller memory, read only, referenced)
 * @param err  receives the rejected field (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL naming the field */
int mw_mdof_dev_phantom_lumped(mw_mdof_dev *dev, const mw_mdof_phantom_lumped *p, mw_param_error *err);

typedef struct mw_mdof_sim_config {
    double T;               /* sample period [s], 1e-6..1; must equal law.T */
    int    substeps;        /* RK4 steps per sample, 1..10000 */
    int    delay;           /* actuator delay [samples], 0..MW_MDOF_SIM_MAX_DELAY */
    int    quantize;        /* 1: the law reads q_q = delta floor(q/delta); 0: q */
    int    control;         /* 1: the law acts; 0: no actuator torque (the free device) */
    double B[36];           /* joint damping, n x n [N m s/rad] */
    double c[6];            /* Coulomb friction per joint [N m] >= 0 */
    double v_c;             /* friction regularisation [rad/s] > 0 */
    double delta[6];        /* encoder resolution per joint [rad/count] > 0 */
    double Ke[36], Be[36];  /* Cartesian spring [N/m] and damper [N s/m], m x m */
    double x_rest[6];       /* the spring's rest point [m] */
    double q0[6], qd0[6];   /* initial state [rad], [rad/s] */
    double qd_max;          /* divergence bound on |q'_i| [rad/s] > 0 (MW_EDIVERGED) */
    mw_law_config law;      /* every channel's law (M, filter, F_max, renderer) */
} mw_mdof_sim_config;

/* Caller-provided outputs, row k of each at t_k; any may be NULL. */
typedef struct mw_mdof_sim_out {
    double *q;          /* N x n joint positions [rad] */
    double *qd;         /* N x n joint velocities [rad/s] */
    double *qq;         /* N x n what the law read [rad] */
    double *tau;        /* N x n actuator torque held over sample k, -tau(k - delay) [N m] */
    double *x;          /* N x m handle fk(q) [m] */
    double *energy;     /* N: (1/2) q'^T M q' + (1/2) e^T Ke e, e = fk(q) - x_rest [J] */
} mw_mdof_sim_out;

/** Defaults for a device of n joints and m axes: T = 1 ms, 10 substeps, no
 * delay, quantize = 1, control = 1, B = 0, c = 0, v_c = 1e-3 rad/s, delta =
 * 1e-6 rad, no environment, at rest at q = 0, qd_max = 1e3 rad/s,
 * mw_law_config_default (M = 0).
 * @param cfg  receives the configuration (caller memory) */
void mw_mdof_sim_config_default(mw_mdof_sim_config *cfg);

/** Checks a configuration against a device (n, m, the ranges above, B and
 * Ke, Be symmetric positive semidefinite by their diagonals and symmetry).
 * @param dev  the device (caller memory, read only)
 * @param cfg  the configuration (caller memory, read only)
 * @param err  receives the rejected field (caller memory; may be NULL)
 * @return MW_OK or MW_EINVAL naming the field */
int mw_mdof_sim_config_check(const mw_mdof_dev *dev, const mw_mdof_sim_config *cfg,
                             mw_param_error *err);

/** Runs N samples from (q0, qd0); the law is primed at fk(q_q(0)).
 * @param dev     the device (caller memory, read only)
 * @param cfg     the configuration (caller memory, read only)
 * @param N       samples
 * @param out     the outputs (caller memory; arrays of N rows or NULL)
 * @param n_done  receives the samples written (caller memory; may be NULL)
 * @param err     receives the rejected field (caller memory; may be NULL)
 * @return MW_OK; MW_EINVAL; MW_EDIVERGED when |q'_i| > qd_max or the state
 *         is not finite; a device function's code (MW_ERANGE: out of reach) */
int mw_mdof_simulate(const mw_mdof_dev *dev, const mw_mdof_sim_config *cfg, size_t N,
                     const mw_mdof_sim_out *out, size_t *n_done, mw_param_error *err);

/** The joint acceleration of the open device (the integrator's right side):
 * q'' = M^-1 (tau - C q' - B q' - friction - J^T (Ke e + Be J q')).
 * @param dev  the device (caller memory, read only)
 * @param cfg  B, c, v_c, Ke, Be, x_rest (caller memory, read only)
 * @param q    joint positions [rad] (caller memory, n doubles, read only)
 * @param qd   joint velocities [rad/s] (caller memory, n doubles, read only)
 * @param tau  applied joint torque [N m] (caller memory, n doubles, read only)
 * @param qdd  receives q'' [rad/s^2] (caller memory, n doubles)
 * @return MW_OK, MW_ERANGE (M not positive definite) or a device function's code */
int mw_mdof_sim_accel(const mw_mdof_dev *dev, const mw_mdof_sim_config *cfg, const double *q,
                      const double *qd, const double *tau, double *qdd);

#ifdef __cplusplus
}
#endif
#endif
