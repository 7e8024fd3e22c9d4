/* SPDX-License-Identifier: BSD-3-Clause */
/* fw.c: the reference firmware's control core and main loop, the same for
 * both variants (hw.h): the frame.h device contract over the byte-stream link
 * of rt/link.h.
 *
 * I/O mode (T = 1 ms): every period sample the encoder, send an IN frame,
 * apply the last valid OUT frame (frame.h). On-device law mode (T = 100 us):
 * the firmware runs mw_law (eq. 4) itself on the accepted PARAM set, applies
 * F_act = -F (eq. 40 sign) plus the OUT frame's exogenous force, and sends a
 * TELEMETRY record every `decim` periods.
 *
 * Safety, all decided inside the period interrupt, so that a fault commands
 * zero force in the period it is seen:
 *  - output only while the last valid OUT frame has MW_OUT_AMP_ENABLE;
 *  - the frame.h watchdog: no valid OUT frame for FW_WATCHDOG_US of device
 *    time -> zero force, amplifier off, until a valid enabling OUT frame;
 *  - the e-stop (PC13, or the virtual input of the TEST command) -> zero
 *    force, amplifier off, MW_IN_ESTOP, while asserted;
 *  - latched faults (MW_IN_FAULT, cleared only by a MODE message, the host's
 *    explicit re-arm): the workspace, |x - x_start| beyond its limit, x_start
 *    the position where the output was first enabled (I/O mode) or the law
 *    started; more than FW_LINK_ERR_LIMIT bad packets in FW_LINK_ERR_WINDOW_US;
 *    the law's own fault; the virtual plant's divergence; a boot after a
 *    watchdog reset;
 *  - the independent watchdog, kicked by the main loop only while the period
 *    interrupt advances (board.c).
 * The workspace is the device's own: the host may be gone. */
#include <string.h>
#include "frame.h"
#include "link.h"
#include "mwidth/law.h"
#include "board.h"
#include "uart.h"
#include "hw.h"

#ifndef FW_VERSION
#define FW_VERSION "0.0.0"
#endif
#ifndef FW_BUILD_ID
#define FW_BUILD_ID 0u
#endif

#define FW_IO_PERIOD_US   1000u
#define FW_LAW_PERIOD_US  100u
/* the OUT-frame watchdog (frame.h: longer than the host's worst cycle, at
 * most a few tens of ms): 20 periods at 1 kHz on a board; 250 in the virtual
 * variant (no mechanics), whose qemu shares a loaded host with the daemon and
 * stalls for up to ~100 ms: the daemon's longest wait for a frame must fit
 * inside the device's watchdog (it refuses to start otherwise) */
#ifdef FW_VIRTUAL_PLANT
#define FW_WATCHDOG_US    250000u
#else
#define FW_WATCHDOG_US    20000u
#endif
#define FW_WORKSPACE_M    0.1       /* I/O mode and PARAMs without one: |x - x_start| [m] */
#define FW_LINK_ERR_LIMIT 50u       /* bad packets per window before the link is a fault */
#define FW_LINK_ERR_WINDOW_US 1000000u

uint32_t fw_stack_free(void);   /* startup.c */

/* ---- state shared by the main loop and the period interrupt ------------- */

/* the OUT-frame mailbox: written by the main loop with interrupts masked */
static volatile uint32_t out_count;         /* valid OUT frames received */
static mw_frame_out out_frame;

/* the accepted PARAM set (main loop) and the one to start (interrupt) */
static mw_law   set_law;                    /* initialised, never stepped */
static uint16_t set_id;
static uint32_t set_crc;
static int32_t  set_lo, set_hi;             /* workspace [count] relative to x_start */
static mw_law   run_law;                    /* the running law (interrupt only) */
static volatile int law_start;              /* main loop -> interrupt: copy set_law */

static volatile uint32_t link_errors;       /* bad packets (main loop) */
static volatile uint16_t last_echo;         /* echo_seq of the last valid OUT frame */
static volatile uint16_t last_in;           /* seq of the last IN frame sent */
static volatile int host_seen;              /* a valid OUT frame since the mode started */
static uint32_t vclock_us;                  /* the virtual plant's own time [us] */
static volatile int test_estop, test_hang;

static struct {
    uint8_t  mode;                           /* MW_LINK_MODE_* */
    uint8_t  decim;
    uint32_t period_us;
    uint32_t tick;                           /* periods since the mode started */
    uint16_t seq;                            /* IN frame / TELEMETRY seq */
    uint32_t seen_out;                       /* out_count at the last period */
    mw_frame_out out;                        /* the last valid OUT frame */
    int      have_out;
    uint32_t since_out_us;                   /* device time since the last valid OUT */
    int      wd_tripped;
    unsigned latched;                        /* FW_FAULT_* */
    int      enabled;                        /* the output stage state */
    int      started;                        /* x_start taken */
    int32_t  x_start, ws_lo, ws_hi;
    uint32_t k;                              /* law periods since the law started */
    int32_t  cmin, cmax;
    uint32_t err_mark, err_window_us;
    /* measurements: the period interrupt's ticks (board_cycles) */
    uint32_t cyc_max, cyc_last;
    uint64_t cyc_sum;
    uint32_t wd_trips;
    uint16_t wd_periods;                     /* the latest trip's since_out [periods] */
} st;

#define FW_FAULT_WORKSPACE 0x1u
#define FW_FAULT_LINK      0x2u
#define FW_FAULT_LAW       0x4u
#define FW_FAULT_PLANT     0x8u
#define FW_FAULT_BOOT      0x10u

static int32_t m_to_counts(double x)
{
    double c = x / hw_delta_m;
    if (c > 2147483647.0)
        return 2147483647;
    if (c < -2147483647.0)
        return -2147483647;
    return (int32_t)c;
}

/* The virtual variant in I/O mode is lock-step with its host, as the
 * daemon's sim backend is with its plant: qemu's USART takes one byte per
 * turn of its main loop, so an OUT frame can need several periods of qemu
 * time to arrive, and the daemon allows one frame of lag on the amplifier
 * state. Once a host has answered, a period waits (at most
 * FW_LOCKSTEP_WAIT periods) for the OUT frame answering the IN frame before
 * the last one (two frames in flight: the one frame of lag the daemon allows);
 * the plant's time, the device time of the frames, still advances exactly T
 * per period. A period that waited in vain ends the lock-step until the next
 * valid OUT frame (the host may be gone: the OUT-frame watchdog then counts
 * free-running periods, as on a board). A board never waits. */
#define FW_LOCKSTEP_WAIT 20u

int fw_period_ready(uint32_t waited)
{
#ifdef FW_VIRTUAL_PLANT
    if (st.mode == MW_LINK_MODE_IO && host_seen && (uint16_t)(last_in - last_echo) > 1u) {
        if (waited < FW_LOCKSTEP_WAIT)
            return 0;
        host_seen = 0;
    }
#else
    (void)waited;
#endif
    return 1;
}

void fw_force_safe(void)
{
    hw_output(0, 0);
    board_amp(0);
}

static void send(const uint8_t *msg, size_t n)
{
    uint8_t wire[MW_LINK_MAX_WIRE];
    size_t w = mw_link_cobs_encode(msg, n, wire, sizeof wire);
    if (w > 0)
        (void)uart_write(wire, w);   /* a full ring counts the drop (uart_stats) */
}

static int32_t add_sat(int32_t a, int32_t b)
{
    int64_t s = (int64_t)a + (int64_t)b;
    if (s > 2147483647)
        return 2147483647;
    if (s < -2147483647)
        return -2147483647;
    return (int32_t)s;
}

/* ---- the period interrupt ------------------------------------------------ */

void fw_period_isr(void)
{
    uint32_t c0, dt;
    uint32_t t, n_out;
    int32_t counts, force = 0;
    int estop, perm, fault;
    uint16_t status;
    uint8_t msg[MW_LINK_TELEM_LEN];

    /* the virtual plant's integration (empty on a board) is the test's
     * mechanics, not the firmware's work: the period's count starts after it
     * (at a Coulomb stick or slip its zero-time search costs ~180 000
     * soft-double instructions, more than the whole period's budget) */
    hw_begin();
    c0 = board_cycles();
    /* device time: the free-running TIM5 clock on a board; the virtual
     * plant's time (T per period, the time its model integrated) in the
     * virtual variant, whose frames qemu may run late (it is not real-time) */
    vclock_us += st.period_us;
    t = hw_variant == FW_VARIANT_VIRTUAL ? vclock_us : board_now_us();
    counts = hw_counts();
    st.tick++;
    while (test_hang) {
        /* TEST HANG: stuck here, the main loop no longer kicks the watchdog */
    }
    /* the mailbox: a new valid OUT frame since the last period? */
    n_out = out_count;
    if (n_out != st.seen_out) {
        uint32_t m = board_irq_save();
        st.out = out_frame;
        board_irq_restore(m);
        st.seen_out = n_out;
        st.have_out = 1;
        st.since_out_us = 0;
        if (st.out.flags & MW_OUT_AMP_ENABLE)
            st.wd_tripped = 0;
    } else if (st.since_out_us < 0x80000000u) {
        st.since_out_us += st.period_us;
    }
    if (st.have_out && !st.wd_tripped && st.since_out_us >= FW_WATCHDOG_US) {
        uint32_t p = st.since_out_us / st.period_us;
        st.wd_tripped = 1;
        st.wd_trips++;
        st.wd_periods = p > 65535u ? 65535u : (uint16_t)p;
    }
    /* bad packets within the window */
    st.err_window_us += st.period_us;
    if (link_errors - st.err_mark > FW_LINK_ERR_LIMIT)
        st.latched |= FW_FAULT_LINK;
    if (st.err_window_us >= FW_LINK_ERR_WINDOW_US) {
        st.err_window_us = 0;
        st.err_mark = link_errors;
    }
    if (hw_fault())
        st.latched |= FW_FAULT_PLANT;
    estop = board_estop_pin() || test_estop;
    perm = st.have_out && (st.out.flags & MW_OUT_AMP_ENABLE) && !st.wd_tripped && !estop;

    if (st.mode == MW_LINK_MODE_LAW) {
        double F;
        if (law_start) {                     /* a new set, at this period boundary */
            run_law = set_law;
            st.ws_lo = set_lo;
            st.ws_hi = set_hi;
            st.k = 0;
            st.started = 0;
            law_start = 0;
        }
        if (!st.started) {
            st.x_start = counts;
            st.started = 1;
        }
        F = mw_law_step(&run_law, (double)counts * hw_delta_m);
        st.k++;
        if (mw_law_status(&run_law) & MW_LAW_FAULT)
            st.latched |= FW_FAULT_LAW;
        force = add_sat(mw_force_to_un(-F), st.out.force_un);
    } else {
        if (perm && !st.enabled && !st.started) {
            st.x_start = counts;
            st.started = 1;
        }
        force = st.out.force_un;
    }
    if (st.started && (counts - st.x_start < st.ws_lo || counts - st.x_start > st.ws_hi))
        st.latched |= FW_FAULT_WORKSPACE;
    fault = st.latched != 0;
    if (!perm || fault)
        force = 0;
    st.enabled = perm && !fault;
    hw_output(force, st.enabled);

    status = (uint16_t)((st.enabled ? MW_IN_AMP_ENABLED : 0u) | (estop ? MW_IN_ESTOP : 0u)
                        | (fault ? MW_IN_FAULT : 0u));
    if (st.mode == MW_LINK_MODE_LAW) {
        if (st.k == 1 || counts < st.cmin)
            st.cmin = counts;
        if (st.k == 1 || counts > st.cmax)
            st.cmax = counts;
        if (st.k % st.decim == 0) {
            mw_link_telem r;
            r.seq = st.seq++;
            r.k = st.k;
            r.t_us = t;
            r.counts = counts;
            r.force_un = force;
            r.status = status;
            r.decim = st.decim;
            r.law_status = (uint8_t)(mw_law_status(&run_law) & (MW_LAW_SATURATED | MW_LAW_FAULT));
            r.counts_min = st.cmin;
            r.out_seq = st.have_out ? st.out.seq : 0u;
            r.counts_max = st.cmax;
            mw_link_encode_telem(&r, msg);
            send(msg, MW_LINK_TELEM_LEN);
            st.cmin = st.cmax = counts;
        }
    } else {
        mw_frame_in f;
        f.seq = st.seq++;
        last_in = f.seq;
        f.counts = counts;
        f.t_us = t;
        f.status = status;
        mw_frame_encode_in(&f, msg);
        send(msg, MW_FRAME_LEN);
    }
    dt = board_cycles() - c0;
    st.cyc_last = dt;
    st.cyc_sum += dt;
    if (dt > st.cyc_max)
        st.cyc_max = dt;
}

/* ---- the main loop: link messages --------------------------------------- */

static void send_ack(uint16_t id, uint8_t what, uint8_t result, uint16_t detail, uint32_t crc)
{
    mw_link_ack a;
    uint8_t msg[MW_LINK_ACK_LEN];
    a.id = id;
    a.what = what;
    a.result = result;
    a.detail = detail;
    a.set_crc = crc;
    mw_link_encode_ack(&a, msg);
    send(msg, MW_LINK_ACK_LEN);
}

static void send_ident(uint16_t nonce)
{
    mw_link_ident id;
    uint8_t msg[MW_LINK_IDENT_LEN];
    memset(&id, 0, sizeof id);
    id.version = MW_LINK_VERSION;
    id.nonce = nonce;
    id.period_us = FW_IO_PERIOD_US;
    id.law_period_us = FW_LAW_PERIOD_US;
    id.delta_m = hw_delta_m;
    id.force_scale_un = 1u;
    id.watchdog_us = FW_WATCHDOG_US;
    id.caps = MW_LINK_CAP_LAW | MW_LINK_CAP_TEST
              | (hw_variant == FW_VARIANT_VIRTUAL ? MW_LINK_CAP_VIRTUAL : 0u);
    id.build_id = FW_BUILD_ID;
    strncpy(id.fw_version, FW_VERSION, MW_LINK_FW_LEN);
    mw_link_encode_ident(&id, msg);
    send(msg, MW_LINK_IDENT_LEN);
}

/* the PARAM field a law.h field name stands for (the NACK's detail) */
static uint16_t param_offset(const char *field)
{
    static const struct { const char *name; uint16_t off; } map[] = {
        { "M", 16 }, { "f0", 24 }, { "w0", 24 }, { "n", 5 }, { "T", 8 }, { "F_max", 72 },
        { "K", 32 }, { "B", 40 }, { "Mp", 48 }, { "Kc", 56 }, { "Bc", 64 }, { "kind", 6 },
    };
    size_t i;
    for (i = 0; field != NULL && i < sizeof map / sizeof map[0]; i++)
        if (strcmp(field, map[i].name) == 0)
            return map[i].off;
    return 0;
}

static void on_param(const uint8_t *buf, size_t len)
{
    mw_link_param p;
    mw_law_config cfg;
    mw_param_error err;
    int why;
    if (mw_link_parse_param(buf, len, &p, &why) != 0)
        return;                           /* a malformed message changes nothing */
    if (!mw_link_param_crc_ok(&p)) {
        send_ack(p.set_id, MW_LINK_T_PARAM, MW_LINK_NACK_CRC, 0, p.set_crc);
        return;
    }
    if (p.T_us != FW_LAW_PERIOD_US) {
        send_ack(p.set_id, MW_LINK_T_PARAM, MW_LINK_NACK_PERIOD, 8, p.set_crc);
        return;
    }
    /* the core designs the cascade of eq. (3) only; the other families need
     * filter.c (not in the freestanding core) */
    if (p.filter_kind != 0 || p.n_sections != 0) {
        send_ack(p.set_id, MW_LINK_T_PARAM, MW_LINK_NACK_FILTER, 4, p.set_crc);
        return;
    }
    if (!(p.x_min <= 0.0 && p.x_max >= 0.0)) {   /* also refuses NaN */
        send_ack(p.set_id, MW_LINK_T_PARAM, MW_LINK_NACK_RANGE, p.x_min <= 0.0 ? 88 : 80, p.set_crc);
        return;
    }
    if (st.mode == MW_LINK_MODE_LAW && law_start) {
        send_ack(p.set_id, MW_LINK_T_PARAM, MW_LINK_NACK_STATE, 0, p.set_crc);
        return;                           /* the last set is not started yet */
    }
    mw_law_config_default(&cfg);
    cfg.M = p.M;
    cfg.n = p.filter_order;
    cfg.f0 = p.f0;
    cfg.w0 = 0.0;
    cfg.T = (double)p.T_us * 1e-6;
    cfg.F_max = p.F_max;
    cfg.renderer = (mw_renderer_kind)p.renderer;
    cfg.K = p.K;
    cfg.B = p.B;
    cfg.Mp = p.Mp;
    cfg.Kc = p.Kc;
    cfg.Bc = p.Bc;
    memset(&err, 0, sizeof err);
    if (p.renderer > MW_RENDERER_INDIRECT || mw_law_init(&set_law, &cfg, &err) != MW_OK) {
        set_id = 0;                       /* set_law may be half-written: no set */
        send_ack(p.set_id, MW_LINK_T_PARAM, MW_LINK_NACK_RANGE,
                 p.renderer > MW_RENDERER_INDIRECT ? 6 : param_offset(err.field), p.set_crc);
        return;
    }
    set_id = p.set_id;
    set_crc = p.set_crc;
    if (p.x_min == 0.0 && p.x_max == 0.0) {
        set_lo = -m_to_counts(FW_WORKSPACE_M);
        set_hi = m_to_counts(FW_WORKSPACE_M);
    } else {
        set_lo = m_to_counts(p.x_min);
        set_hi = m_to_counts(p.x_max);
    }
    send_ack(p.set_id, MW_LINK_T_PARAM, MW_LINK_ACK_OK, 0, p.set_crc);
}

/* a mode change stops the period, starts it again at the mode's T with the
 * output off and the faults cleared (the host's re-arm) */
static void start_mode(uint8_t mode, uint8_t decim)
{
    uint32_t T = mode == MW_LINK_MODE_LAW ? FW_LAW_PERIOD_US : FW_IO_PERIOD_US;
    board_period_stop();
    fw_force_safe();
    memset(&st, 0, sizeof st);
    st.mode = mode;
    st.decim = decim;
    st.period_us = T;
    st.ws_lo = -m_to_counts(FW_WORKSPACE_M);
    st.ws_hi = m_to_counts(FW_WORKSPACE_M);
    st.err_mark = link_errors;
    st.seen_out = out_count;
    host_seen = 0;
    law_start = mode == MW_LINK_MODE_LAW;
    (void)hw_init((double)T * 1e-6);
    board_period_start(T);
}

static void on_mode(const uint8_t *buf, size_t len)
{
    mw_link_mode m;
    int why;
    if (mw_link_parse_mode(buf, len, &m, &why) != 0)
        return;
    if (m.mode == MW_LINK_MODE_IO) {
        start_mode(MW_LINK_MODE_IO, 0);
        send_ack(m.set_id, MW_LINK_T_MODE, MW_LINK_ACK_OK, 0, 0);
    } else if (m.mode == MW_LINK_MODE_LAW) {
        if (set_id == 0 || m.set_id != set_id || m.decim == 0) {
            send_ack(m.set_id, MW_LINK_T_MODE, MW_LINK_NACK_STATE, 0, 0);
            return;
        }
        if (st.mode == MW_LINK_MODE_LAW) {   /* same period: the next boundary takes it */
            st.decim = m.decim;
            law_start = 1;
        } else {
            start_mode(MW_LINK_MODE_LAW, m.decim);
        }
        send_ack(m.set_id, MW_LINK_T_MODE, MW_LINK_ACK_OK, 0, set_crc);
    } else {
        send_ack(m.set_id, MW_LINK_T_MODE, MW_LINK_NACK_UNSUPPORTED, 0, 0);
    }
}

static void send_stats(void)
{
    mw_link_stats r;
    uart_stats u;
    uint8_t msg[MW_LINK_STATS_LEN];
    uint32_t m = board_irq_save();
    r.faults = (uint16_t)st.latched;
    r.periods = st.tick;
    r.cycles_last = st.cyc_last;
    r.cycles_max = st.cyc_max;
    r.cycles_mean = st.tick ? (uint32_t)(st.cyc_sum / st.tick) : 0u;
    r.wd_trips = st.wd_trips;
    r.wd_periods = st.wd_periods;
    board_irq_restore(m);
    uart_get_stats(&u);
    r.cycle_hz = board_cycles_hz();
    r.link_errors = link_errors;
    r.out_frames = out_count;
    r.tx_dropped = u.tx_dropped;
    r.stack_free = fw_stack_free();
    mw_link_encode_stats(&r, msg);
    send(msg, MW_LINK_STATS_LEN);
}

static void on_test(const uint8_t *buf, size_t len)
{
    mw_link_test x;
    int why;
    if (mw_link_parse_test(buf, len, &x, &why) != 0)
        return;
    if (x.key != MW_LINK_TEST_KEY) {
        send_ack(x.command, MW_LINK_T_TEST, MW_LINK_NACK_RANGE, 4, 0);
        return;
    }
    switch (x.command) {
    case MW_LINK_TEST_HANG:
        send_ack(x.command, MW_LINK_T_TEST, MW_LINK_ACK_OK, 0, 0);
        test_hang = 1;
        break;
    case MW_LINK_TEST_ESTOP_ON:
    case MW_LINK_TEST_ESTOP_OFF:
        test_estop = x.command == MW_LINK_TEST_ESTOP_ON;
        send_ack(x.command, MW_LINK_T_TEST, MW_LINK_ACK_OK, 0, 0);
        break;
    case MW_LINK_TEST_STATS:
        send_stats();
        break;
    default:
        send_ack(x.command, MW_LINK_T_TEST, MW_LINK_NACK_UNSUPPORTED, 0, 0);
    }
}

static void on_message(const uint8_t *buf, size_t len)
{
    int why;
    switch (buf[0]) {
    case MW_LINK_T_OUT: {
        mw_frame_out f;
        if (mw_frame_parse_out(buf, len, &f, &why) == 0) {
            uint32_t m = board_irq_save();
            out_frame = f;
            out_count++;
            last_echo = f.echo_seq;
            host_seen = 1;
            board_irq_restore(m);
        } else {
            link_errors++;
        }
        break;
    }
    case MW_LINK_T_HELLO: {
        mw_link_hello h;
        if (mw_link_parse_hello(buf, len, &h, &why) == 0)
            send_ident(h.nonce);
        break;
    }
    case MW_LINK_T_PARAM:
        on_param(buf, len);
        break;
    case MW_LINK_T_MODE:
        on_mode(buf, len);
        break;
    case MW_LINK_T_TEST:
        on_test(buf, len);
        break;
    default:
        break;                              /* a device-to-host type: ignored */
    }
}

int main(void)
{
    static mw_link_decoder dec;
    uint32_t last_tick = 0;
    uint8_t zero = 0;
    board_init();
    fw_force_safe();
    board_wdog_start();
    mw_link_decoder_init(&dec);
    start_mode(MW_LINK_MODE_IO, 0);
    if (board_reset_cause() == FW_RESET_IWDG)
        st.latched |= FW_FAULT_BOOT;        /* stays off until the host re-arms (MODE) */
    (void)uart_write(&zero, 1);            /* ends a stranger's partial packet */
    send_ident(0);
    for (;;) {
        int c, ev;
        while ((c = uart_getc()) >= 0) {
            ev = mw_link_push(&dec, (uint8_t)c);
            if (ev == MW_LINK_EV_MSG)
                on_message(dec.msg, dec.msg_len);
            else if (ev < 0)
                link_errors++;
        }
        /* the watchdog is fed only while the period interrupt advances */
        if (st.tick != last_tick) {
            last_tick = st.tick;
            board_wdog_kick();
        }
        uart_pump();
        board_idle();
    }
}
