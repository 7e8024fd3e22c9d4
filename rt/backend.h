/* backend.h: the device interface of mwidth-rtd (STYLE.md section 3), one
 * struct of function pointers per backend: rt/backend_sim.c (the library's
 * plant simulator, default) and rt/backend_usb.c (libusb-1.0, protocol in
 * rt/frame.h). A device handle is opaque and owned by its backend. */
#ifndef MW_RT_BACKEND_H
#define MW_RT_BACKEND_H

#include <stddef.h>
#include <stdint.h>
#include "config.h"
#include "frame.h"

typedef struct mw_dev mw_dev;

struct mw_backend {
    const char *name;                     /* "sim", "usb" */
    /* Opens the device: MW_OK, or a negative MW_* code with a one-line reason
     * in msg. May allocate (before the loop). */
    int  (*open)(mw_dev **d, const mw_rt_config *cfg, char *msg, size_t msglen);
    /* Releases everything; safe on NULL. */
    void (*close)(mw_dev *d);
    /* One encoder frame (seq, counts, status). Waits at most usb.timeout_ms.
     * MW_OK, MW_ETIMEDOUT, MW_ENODEV, MW_EIO or MW_EPROTO (malformed frame).
     * No allocation. */
    int  (*read_counts)(mw_dev *d, mw_frame_in *f);
    /* Actuator force F_act [N] (F_act = -F of eq. 4, plus any exogenous
     * force) and the amplifier enable. amp_on = 0 must zero the output stage.
     * MW_OK or a negative MW_* code. No allocation. */
    int  (*write_force)(mw_dev *d, double F_act_N, int amp_on);
    /* Text of the last backend error (libusb's name), never NULL. */
    const char *(*last_error)(mw_dev *d);
};

extern const struct mw_backend mw_backend_sim;
extern const struct mw_backend mw_backend_usb;

/* The backend for cfg->backend. */
const struct mw_backend *mw_backend_for(int kind);

#endif
