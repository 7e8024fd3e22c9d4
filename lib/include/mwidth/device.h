/* SPDX-License-Identifier: BSD-3-Clause */
/* device.h: the robot and its coupling environment (Sec. II, eqs. 1 and 8 of
 * the M-Width paper) and the built-in presets of Tables III and IV.
 *   device:      m [kg], b [N*s/m], Coulomb friction c [N], encoder delta [m/count]
 *   environment: Z_e(s) = me s + be + ke/s:  me [kg], be [N*s/m], ke [N/m]
 * Table III lists m, b only (its masses are in grams: 50 g is 0.050 kg); its
 * devices get c = 0 N and the Phantom's delta = 52.5 um here. */
#ifndef MWIDTH_DEVICE_H
#define MWIDTH_DEVICE_H

#include "mwidth/errors.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct mw_device {
    double m;      /* moving mass [kg], 1e-4..1e4 */
    double b;      /* viscous damping [N*s/m], >= 0 */
    double c;      /* Coulomb friction [N], >= 0 */
    double delta;  /* encoder resolution [m/count], > 0 */
} mw_device;

typedef struct mw_env {
    double me;     /* environment mass [kg], >= 0 */
    double be;     /* environment damping [N*s/m], >= 0 */
    double ke;     /* environment stiffness [N/m], >= 0 */
} mw_env;

/* Presets by name: devices "small", "medium", "large" (Table III),
 * "phantom-l2", "phantom-l1" (Table IV, delta = 52.5 um); environments "none",
 * "soft", "medium", "rigid" (Table III). MW_EINVAL for an unknown name. */
int mw_device_preset(const char *name, mw_device *dev);
int mw_env_preset(const char *name, mw_env *env);
/* The i-th preset name (i = 0, 1, ...), NULL past the last. */
const char *mw_device_preset_name(int i);
const char *mw_env_preset_name(int i);
/* m in [1e-4, 1e4] kg, b in [0, 1e5] N*s/m, c in [0, 1e4] N, delta in
 * [1e-12, 1] m; me in [0, 1e4] kg, be in [0, 1e5] N*s/m, ke in [0, 1e9] N/m. */
int mw_device_check(const mw_device *dev, mw_param_error *err);
int mw_env_check(const mw_env *env, mw_param_error *err);

#ifdef __cplusplus
}
#endif
#endif
