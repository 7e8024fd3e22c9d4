/* SPDX-License-Identifier: BSD-3-Clause */
/* version.h: package version of libmwidth (the ABI version is the SONAME,
 * libmwidth.so.MW_SOVERSION, and moves only when public structs or
 * signatures change). Generated from the top-level VERSION file by `make`
 * (template lib/version.h.in): edit VERSION, not this file. */
#ifndef MWIDTH_VERSION_H
#define MWIDTH_VERSION_H

#ifdef __cplusplus
extern "C" {
#endif

#define MW_VERSION_MAJOR 0
#define MW_VERSION_MINOR 1
#define MW_VERSION_PATCH 0
#define MW_VERSION_STRING "0.1.0"

/** The version of the library actually linked.
 * @return "MAJOR.MINOR.PATCH", a static string (compare MW_VERSION_STRING,
 *         the version compiled against) */
const char *mw_version(void);

#ifdef __cplusplus
}
#endif
#endif
