/* safety.h: the per-cycle safety checks of mwidth-rtd. Each returns MW_OK or
 * the fault code that makes the loop command zero force and disable the
 * amplifier before anything else:
 *   MW_ESTALE    sequence number not advancing for stale_frames cycles
 *   MW_EJUMP     |counts[k] - counts[k-1]| * delta > v_max * T
 *   MW_ESTOP     e-stop asserted (device status bit or GPIO line)
 *   MW_EIO       device reports a fault
 *   MW_ERANGE    |F_act| > force_limit [N], or F_act not finite
 *   MW_EOVERRUN  one wake-up later than overrun_fault [ns], or
 *                overrun_max_consecutive overruns (> overrun [ns]) in a row
 * Dependency-free, no allocation. */
#ifndef MW_RT_SAFETY_H
#define MW_RT_SAFETY_H

#include <stdint.h>

typedef struct mw_safety {
    /* limits */
    double   force_limit_N;
    int64_t  jump_counts;          /* largest allowed |delta counts| per period */
    int      stale_frames;
    int64_t  overrun_ns, overrun_fault_ns;
    int      overrun_max_consecutive;
    /* state */
    int      have_frame;
    uint16_t last_seq;
    int32_t  last_counts;
    int      stale_run;
    int      repeated;             /* the last frame repeated the previous sequence number */
    int      overrun_run;
    uint64_t overruns;             /* total late wake-ups */
} mw_safety;

/* jump_counts = floor(v_max * T / delta). */
void mw_safety_init(mw_safety *s, double force_limit_N, double v_max_m_s, double T_s,
                    double delta_m, int stale_frames, int64_t overrun_ns,
                    int64_t overrun_fault_ns, int overrun_max_consecutive);
/* Status bits are the MW_IN_* of frame.h. A frame repeating the previous
 * sequence number (fewer than stale_frames times) returns MW_OK with
 * s->repeated = 1: its counts are not new and the caller holds its output. */
int  mw_safety_frame(mw_safety *s, uint16_t seq, int32_t counts, uint16_t status);
int  mw_safety_force(const mw_safety *s, double F_act_N);
/* *late = 1 when this wake-up counts as an overrun. */
int  mw_safety_latency(mw_safety *s, int64_t latency_ns, int *late);
/* "stale frame: sequence 17 repeated for 3 cycles"-style reason for a fault code. */
const char *mw_fault_reason(int code);

#endif
