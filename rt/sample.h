/* SPDX-License-Identifier: BSD-3-Clause */
/* sample.h: the backend-neutral encoder sample of mwidth-rtd. Every backend
 * (rt/backend.h) turns what its device sends into one of these per period, so
 * the safety checks (rt/safety.h) and the loop never see a transport's frame
 * layout: the USB backend maps its rt/frame.h IN frame onto it, a simulator or
 * an EtherCAT/serial backend fills only what its device really provides and
 * says which fields those are in its capability bits (MW_CAP_*).
 * Dependency-free (stdint only): also built into the fuzz targets. */
#ifndef MW_RT_SAMPLE_H
#define MW_RT_SAMPLE_H

#include <stdint.h>

/* device status, backend-neutral */
#define MW_SAMPLE_AMP_ENABLED 0x0001u  /* the device's output stage is enabled */
#define MW_SAMPLE_ESTOP       0x0002u  /* the device's own e-stop input is asserted */
#define MW_SAMPLE_FAULT       0x0004u  /* device-side fault (over-current, over-temperature) */

/* which sample fields a backend's device really provides; the frame checks of
 * rt/safety.h skip the ones a backend does not claim */
#define MW_CAP_SEQ        0x0001u  /* seq is the device's own frame counter */
#define MW_CAP_TIME       0x0002u  /* t_us is the device's own clock */
#define MW_CAP_AMP_STATUS 0x0004u  /* MW_SAMPLE_AMP_ENABLED reports the output stage */

typedef struct mw_sample {
    uint16_t seq;      /* frame counter, +1 per device period, modulo 2^16 (a wider
                          counter passes its low 16 bits) */
    int32_t  counts;   /* encoder position [count] */
    uint32_t t_us;     /* device clock when the sample was taken [us], modulo 2^32
                          (a finer or wider clock passes its low 32 bits of us) */
    uint32_t flags;    /* MW_SAMPLE_* */
} mw_sample;

#endif
