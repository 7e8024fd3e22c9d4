/* SPDX-License-Identifier: BSD-3-Clause */
/* version.c: the linked library's version string (compare with MW_VERSION_STRING). */
#include "mwidth/version.h"
#include "internal.h"

MW_API const char *mw_version(void)
{
    return MW_VERSION_STRING;
}
