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

/** A device preset by name: "small", "medium", "large" (Table III),
 * "phantom-l2", "phantom-l1" (Table IV, delta = 52.5 um).
 * @param name  preset name, NUL-terminated (caller memory)
 * @param dev   receives m [kg], b [N*s/m], c [N], delta [m/count] (caller memory)
 * @return MW_OK, or MW_EINVAL for an unknown name (dev untouched) */
int mw_device_preset(const char *name, mw_device *dev);
/** The workspace half-width of a device preset: the device may move at most
 * this far [m] from its start position, either way (|x - x_start| <=
 * workspace_m). The Phantom presets: +-0.19 m, half the 381 mm width of the
 * Phantom Premium 1.5's published 381 x 267 x 191 mm workspace (the first
 * joint moves the stylus along the width); Table III's abstract devices get
 * the Phantom's value.
 * @param name         preset name, NUL-terminated (caller memory)
 * @param workspace_m  receives the half-width [m] (caller memory)
 * @return MW_OK, or MW_EINVAL for an unknown name (*workspace_m untouched) */
int mw_device_preset_workspace(const char *name, double *workspace_m);
/** An environment preset by name: "none", "soft", "medium", "rigid" (Table III).
 * @param name  preset name, NUL-terminated (caller memory)
 * @param env   receives me [kg], be [N*s/m], ke [N/m] (caller memory)
 * @return MW_OK, or MW_EINVAL for an unknown name (env untouched) */
int mw_env_preset(const char *name, mw_env *env);
/** The i-th device preset name, to list the presets.
 * @param i  index 0, 1, ...
 * @return a static string, or NULL past the last (and for i < 0) */
const char *mw_device_preset_name(int i);
/** The i-th environment preset name, to list the presets.
 * @param i  index 0, 1, ...
 * @return a static string, or NULL past the last (and for i < 0) */
const char *mw_env_preset_name(int i);
/** Checks a device: m in [1e-4, 1e4] kg, b in [0, 1e5] N*s/m, c in [0, 1e4] N,
 * delta in [1e-12, 1] m, all finite.
 * @param dev  the device (caller memory, read only)
 * @param err  receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL with *err naming the field */
int mw_device_check(const mw_device *dev, mw_param_error *err);
/** Checks an environment: me in [0, 1e4] kg, be in [0, 1e5] N*s/m, ke in
 * [0, 1e9] N/m, all finite.
 * @param env  the environment (caller memory, read only)
 * @param err  receives the rejected field and its range (caller memory; may be NULL)
 * @return MW_OK, or MW_EINVAL with *err naming the field */
int mw_env_check(const mw_env *env, mw_param_error *err);

#ifdef __cplusplus
}
#endif
#endif
