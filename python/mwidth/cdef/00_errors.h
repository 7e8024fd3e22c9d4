/* SPDX-License-Identifier: BSD-3-Clause */
enum mw_error { MW_OK = 0, MW_EINVAL = -1, MW_ERANGE = -2, MW_EIO = -3, MW_ETIMEDOUT = -4,
    MW_ENODEV = -5, MW_EPERM = -6, MW_EOVERRUN = -7, MW_ENOMEM = -8, MW_ENOCONV = -9,
    MW_EDIVERGED = -10, MW_EPROTO = -11, MW_EFAULT = -12, MW_ESTALE = -13, MW_ESTOP = -14,
    MW_EJUMP = -15, MW_ESTATE = -16, MW_EUNSTABLE = -17 };
#define MW_ERROR_COUNT 18
typedef struct mw_param_error {
    const char *field; const char *unit; double lo, hi; int lo_open, hi_open;
    double got; const char *why;
} mw_param_error;
int mw_param_error_format(const mw_param_error *e, char *buf, size_t len);
const char *mw_strerror(int code);
const char *mw_error_name(int code);
const char *mw_version(void);
