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
#define MW_VERSION_MINOR 2
#define MW_VERSION_PATCH 0
#define MW_VERSION_STRING "0.2.0.dev0"

/** The version of the library actually linked.
 * @return "MAJOR.MINOR.PATCH", or "MAJOR.MINOR.PATCH.devN" between releases
 *         (the numbers are those of the next release), a static string
 *         (compare MW_VERSION_STRING, the version compiled against) */
const char *mw_version(void);

#ifdef __cplusplus
}
#endif
#endif
