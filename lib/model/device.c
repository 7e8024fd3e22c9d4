/* SPDX-License-Identifier: BSD-3-Clause */
/* device.c: device and environment parameters with the presets of Tables III
 * (masses converted from grams to kg) and IV of the M-Width paper. SI units. */
#include <string.h>
#include "mwidth/device.h"
#include "internal.h"

#define PHANTOM_DELTA 52.5e-6   /* m/count, Sec. VII-B */

/* Workspace half-width [m] around the start position. The Phantom Premium
 * 1.5's published workspace is 381 x 267 x 191 mm (W x H x D); the paper's
 * axis is its first revolute joint, which moves the stylus sideways, along
 * the 381 mm width: +-0.19 m from the centre. Table III's devices are
 * abstract (m and b only) desktop devices of the Phantom's class, so they
 * get the same +-0.19 m. */
#define PHANTOM_WORKSPACE 0.19

static const struct { const char *name; mw_device d; double workspace; } devices[] = {
    { "small",      { 0.050, 0.05, 0.0,  PHANTOM_DELTA }, PHANTOM_WORKSPACE },
    { "medium",     { 0.200, 0.15, 0.0,  PHANTOM_DELTA }, PHANTOM_WORKSPACE },
    { "large",      { 0.500, 1.00, 0.0,  PHANTOM_DELTA }, PHANTOM_WORKSPACE },
    { "phantom-l2", { 0.094, 0.13, 0.11, PHANTOM_DELTA }, PHANTOM_WORKSPACE },  /* Table IV, sum of squares */
    { "phantom-l1", { 0.088, 0.14, 0.08, PHANTOM_DELTA }, PHANTOM_WORKSPACE },  /* Table IV, sum of |.| */
};

static const struct { const char *name; mw_env e; } envs[] = {
    { "none",   { 0.0,   0.0, 0.0    } },
    { "soft",   { 0.100, 1.0, 10.0   } },
    { "medium", { 0.200, 5.0, 500.0  } },
    { "rigid",  { 0.050, 1.0, 1000.0 } },
};

#define COUNT(a) (int)(sizeof(a) / sizeof((a)[0]))

MW_API int mw_device_preset(const char *name, mw_device *dev)
{
    int i;
    for (i = 0; name && i < COUNT(devices); i++)
        if (strcmp(name, devices[i].name) == 0) {
            *dev = devices[i].d;
            return MW_OK;
        }
    return MW_EINVAL;
}

MW_API int mw_device_preset_workspace(const char *name, double *workspace_m)
{
    int i;
    for (i = 0; name && i < COUNT(devices); i++)
        if (strcmp(name, devices[i].name) == 0) {
            *workspace_m = devices[i].workspace;
            return MW_OK;
        }
    return MW_EINVAL;
}

MW_API int mw_env_preset(const char *name, mw_env *env)
{
    int i;
    for (i = 0; name && i < COUNT(envs); i++)
        if (strcmp(name, envs[i].name) == 0) {
            *env = envs[i].e;
            return MW_OK;
        }
    return MW_EINVAL;
}

MW_API const char *mw_device_preset_name(int i)
{
    return (i >= 0 && i < COUNT(devices)) ? devices[i].name : NULL;
}

MW_API const char *mw_env_preset_name(int i)
{
    return (i >= 0 && i < COUNT(envs)) ? envs[i].name : NULL;
}

/* Physical ranges: wide enough for any back-drivable robot (a 0.1 g stylus to a
 * 10 t exoskeleton rig), narrow enough that no analysis meets denormals or
 * overflow (b T / m and ke T^2 / m stay representable for every accepted T). */
#define MASS_MIN   1e-4   /* kg */
#define MASS_MAX   1e4    /* kg */
#define DAMP_MAX   1e5    /* N*s/m */
#define FRIC_MAX   1e4    /* N */
#define DELTA_MIN  1e-12  /* m/count */
#define DELTA_MAX  1.0    /* m/count */
#define STIFF_MAX  1e9    /* N/m */

MW_API int mw_device_check(const mw_device *dev, mw_param_error *err)
{
    int rc = mw__check_range(err, "m", "kg", dev->m, MASS_MIN, MASS_MAX, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "b", "N*s/m", dev->b, 0.0, DAMP_MAX, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "c", "N", dev->c, 0.0, FRIC_MAX, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "delta", "m", dev->delta, DELTA_MIN, DELTA_MAX, 0, 0);
    return rc;
}

MW_API int mw_env_check(const mw_env *env, mw_param_error *err)
{
    int rc = mw__check_range(err, "me", "kg", env->me, 0.0, MASS_MAX, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "be", "N*s/m", env->be, 0.0, DAMP_MAX, 0, 0);
    if (rc == MW_OK)
        rc = mw__check_range(err, "ke", "N/m", env->ke, 0.0, STIFF_MAX, 0, 0);
    return rc;
}
