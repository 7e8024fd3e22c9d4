/* SPDX-License-Identifier: BSD-3-Clause */
/* report.h: the summary of one mwidth-rtd run, as cyclictest prints it: the
 * text block on stdout ("# ..." lines, latency histogram, overruns, log
 * accounting, sweep verdict, exit) and the JSON file of --json (keys carry
 * their units). */
#ifndef MW_RT_REPORT_H
#define MW_RT_REPORT_H

#include <stdio.h>
#include "config.h"
#include "hist.h"
#include "rtd.h"
#include "rtsys.h"

typedef struct mw_report {
    const mw_rt_config  *cfg;
    const mw_rtd_result *res;
    const mw_hist       *hist;
    const mw_rt_status  *rts;
    const char          *backend;   /* backend name */
    double               M;         /* virtual mass in effect at the end [kg] */
    int                  histogram_rows;
} mw_report;

/* The text summary. Returns 0, or the errno of a failed write. */
int mw_report_text(const mw_report *r, FILE *out);
/* The JSON summary. Returns 0, or the errno of a failed write. */
int mw_report_json(const mw_report *r, FILE *out);
/* The JSON of a dry run (--dry-run --json): the configuration the run would
 * take and the preflight's verdict ("OK", "UNSAFE (forced)", "REFUSE"), with
 * the stable and allowed ranges [kg] (null where none) and the eq. 37 noise
 * bound. Returns 0, or the errno of a failed write. */
struct mw_preflight;
int mw_report_dry_json(const mw_rt_config *cfg, const struct mw_preflight *pf, const char *backend,
                       const char *verdict, FILE *out);

#endif
