/* SPDX-License-Identifier: BSD-3-Clause */
/* link.h: the mwidth-rtd byte-stream link, protocol version 1: the frames of
 * rt/frame.h and the messages below over any byte stream (a UART, USB CDC-ACM,
 * a pty). Host (rt/backend_serial.c) and device firmware compile this header
 * and rt/link.c; both are freestanding C99 (stdint/stddef/string only, no
 * globals, no allocation, caller-owned state).
 *
 * Framing. Every message is sent as COBS(message) followed by one 0x00
 * delimiter. COBS (consistent overhead byte stuffing) removes every 0x00 from
 * the message, so a delimiter is always a message boundary: after a lost,
 * inserted or corrupted byte the reader loses at most the message(s) the byte
 * touched and is back in step at the next 0x00. COBS rather than SLIP: its
 * overhead is bounded and small (at most one byte per started 254, so a
 * 16-byte frame is always 17 bytes + delimiter = 18 bytes on the wire,
 * whatever its content), where
 * SLIP's escapes can double a message and make a frame's air time depend on
 * its counts. A sender may send extra 0x00 (an empty packet) at any time, for
 * instance one before its first message to end a stranger's partial packet;
 * the reader ignores empty packets (it counts them, as no error).
 *
 * Messages. Every message has a fixed size given by its type (byte 0), the
 * protocol version at byte 1, and ends in the CRC-16/CCITT-FALSE of all the
 * bytes before it (rt/frame.h: poly 0x1021, init 0xFFFF; "123456789" ->
 * 0x29B1), little-endian, as the frames of rt/frame.h do: an IN or OUT frame
 * travels byte for byte as frame.h defines it ('M' and 'F' are its magics).
 * All multi-byte fields little-endian; f64 = IEEE-754 binary64, so the device
 * runs the very doubles the host analysed (the on-device law equals the host
 * library's bit for bit). Reserved fields are 0 and a reader refuses others.
 *
 *  type  dir        size  message
 *  'M'   dev->host    16  IN frame (rt/frame.h): one per period T in I/O mode
 *  'F'   host->dev    16  OUT frame (rt/frame.h): answers each IN frame; in
 *                         law mode one per telemetry record (see 'T')
 *  'H'   host->dev     8  HELLO: asks for an IDENT
 *  'I'   dev->host    64  IDENT: sent when the link opens and on each HELLO
 *  'P'   host->dev   296  PARAM: a parameter set for the on-device law
 *  'A'   dev->host    16  ACK/NACK of a PARAM, MODE, TEST or HELLO
 *  'C'   host->dev    10  MODE: I/O mode or on-device-law mode
 *  'T'   dev->host    36  TELEMETRY: one record per `decim` law periods
 *  'X'   host->dev    10  TEST: "hang" (independent-watchdog test), e-stop, stats
 *  'S'   dev->host    48  STATS: the device's counters, answers TEST STATS
 *
 * I/O mode (rt/backend_serial.c). The device sends one IN frame per period T
 * on its own clock, from the IDENT on; the host sends one OUT frame per host
 * period, normally one per IN frame, and also when no new IN frame came within
 * serial.wait_us (its echo_seq then repeats the last IN frame's seq), so the
 * device applies the latest valid OUT frame whenever it arrives, whatever the
 * ratio of OUT to IN frames. The host takes the newest IN frame it holds; the
 * frames it passed over are lost frames to it. The device's watchdog
 * (IDENT watchdog_us) must be longer than the host's longest gap between two
 * OUT frames, T + serial.wait_us, or a wait can trip it (the host warns).
 *
 * HELLO 'H' (8 bytes)
 *   0 u8 'H'  1 u8 version  2 u16 nonce (echoed by the IDENT)  4 u16 reserved
 *   6 u16 CRC
 *
 * IDENT 'I' (64 bytes). Its layout is frozen for every protocol version, so a
 * host can always tell which version a device speaks.
 *   0 u8  'I'            1 u8  protocol version (MW_LINK_VERSION)
 *   2 u16 nonce          the HELLO's nonce; 0 when sent unsolicited at open
 *   4 u32 period_us      I/O-mode period T [us] (one IN frame per T)
 *   8 u32 law_period_us  on-device-law period [us]; 0: no law mode
 *  12 f64 delta_m        encoder resolution [m/count] (device.delta)
 *  20 u32 force_scale_un OUT force unit [uN per unit]; 1 in version 1 (uN)
 *  24 u32 watchdog_us    the device's OUT-frame watchdog timeout [us]
 *  28 u32 caps           MW_LINK_CAP_* bits
 *  32 u32 build_id       e.g. the first 32 bits of the source revision
 *  36 c24 fw_version     firmware version text, NUL-padded (no NUL needed
 *                        when all 24 are used)
 *  60 u16 reserved       62 u16 CRC
 *
 * PARAM 'P' (296 bytes): one set for mw_law (lib/include/mwidth/law.h), sent
 * only after the host's preflight gate accepted it at the device's law
 * period. The device checks it (range, its own CRC, T), answers with an ACK
 * or NACK, and applies an accepted set atomically at a period boundary.
 *   0 u8  'P'    1 u8 version   2 u16 set_id (host-chosen, != 0)
 *   4 u8  filter_kind   (mw_filter_kind: 0 cascade, 1 butter, 2 bessel, 3 sos)
 *   5 u8  filter_order  (0..8; cascade: n of eq. 3)
 *   6 u8  renderer      (mw_renderer_kind: 0 direct, 1 indirect)
 *   7 u8  n_sections    (sos: rows of sos[] in use, 1..4; else 0)
 *   8 u32 T_us          the period the set was analysed at [us]
 *  12 u32 reserved
 *  16 f64 M [kg]       24 f64 f0 [Hz] (0 for sos)
 *  32 f64 K [N/m]      40 f64 B [N*s/m]          (direct)
 *  48 f64 Mp [kg]      56 f64 Kc [N/m]   64 f64 Bc [N*s/m]   (indirect)
 *  72 f64 F_max [N]    the force limit of the law (saturation)
 *  80 f64 x_min [m]    88 f64 x_max [m]   workspace the device enforces on
 *                      its own (zero force and amplifier off outside);
 *                      x_min = x_max = 0: none
 *  96 f64 sos[4][6]    b0 b1 b2 1 a1 a2 per row (sos only; else all 0)
 * 288 u32 set_crc      CRC-32 (IEEE 802.3: reflected poly 0xEDB88320, init
 *                      and xorout 0xFFFFFFFF; "123456789" -> 0xCBF43926) of
 *                      bytes 2..287: the set's own check, kept by the device
 *                      and echoed in its ACK so the host knows which content runs
 * 292 u16 reserved     294 u16 CRC
 *
 * ACK 'A' (16 bytes)
 *   0 u8  'A'  1 u8 version
 *   2 u16 id       the PARAM's set_id, the MODE's set_id, the HELLO's nonce
 *   4 u8  what     the type answered ('P', 'C', 'X', 'H')
 *   5 u8  result   MW_LINK_ACK_OK (0) or an MW_LINK_NACK_* reason
 *   6 u16 detail   NACK_RANGE: the byte offset of the refused PARAM field;
 *                  else 0
 *   8 u32 set_crc  PARAM: the set_crc received; MODE: the set_crc of the set
 *                  now running (0 in I/O mode)
 *  12 u16 reserved 14 u16 CRC
 *
 * MODE 'C' (10 bytes)
 *   0 u8 'C'  1 u8 version
 *   2 u16 set_id   law mode: the accepted set to run; I/O mode: 0
 *   4 u8  mode     MW_LINK_MODE_IO or MW_LINK_MODE_LAW
 *   5 u8  decim    law mode: law periods per TELEMETRY record, 1..255
 *                  (10 at 10 kHz: 1 kHz records); I/O mode: 0
 *   6 u16 reserved 8 u16 CRC
 * In law mode the host keeps sending OUT frames, one per TELEMETRY record
 * (echo_seq = the record's seq): MW_OUT_AMP_ENABLE is the host's permission
 * (clear: the device commands zero force and disables the amplifier at once),
 * force_un an exogenous force added to the law's output, and every valid OUT
 * frame feeds the device's watchdog as in I/O mode.
 *
 * TELEMETRY 'T' (36 bytes), law mode, one per `decim` law periods
 *   0 u8  'T'  1 u8 version
 *   2 u16 seq       +1 per record (wraps), as an IN frame's seq
 *   4 u32 k         law periods since the law started (wraps)
 *   8 u32 t_us      device clock at the sample of this record [us]
 *  12 i32 counts    encoder counts of that sample [count]
 *  16 i32 force_un  the force F_act commanded at that sample [uN]
 *  20 u16 status    MW_IN_* bits (rt/frame.h)
 *  22 u8  decim     law periods per record
 *  23 u8  law_status mw_law_status() bits (MW_LAW_SATURATED, _FAULT)
 *  24 i32 counts_min 28 i32 counts_max   extremes of the counts over the
 *                   record's decim periods (excursions between records)
 *  32 u16 out_seq  the seq of the OUT frame whose force_un this record's
 *                  force includes (0: none yet; a host numbers its OUT
 *                  frames from 1 and skips 0 when the seq wraps), so that
 *                  a host whose frames arrive late still knows the law's share
 *  34 u16 CRC
 *
 * TEST 'X' (10 bytes)
 *   0 u8 'X'  1 u8 version  2 u16 command (MW_LINK_TEST_HANG)
 *   4 u32 key MW_LINK_TEST_KEY (a command without it is refused)
 *   8 u16 CRC
 * HANG: the firmware stops in a loop that no longer feeds its independent
 * watchdog (IWDG); the IWDG resets the MCU and the amplifier stays disabled
 * after boot. Firmware without the test answers NACK_UNSUPPORTED.
 * ESTOP_ON / ESTOP_OFF: assert / release a virtual e-stop input, ORed with
 * the device's e-stop pin. STATS: the device answers with a STATS message.
 *
 * STATS 'S' (48 bytes)
 *   0 u8  'S'  1 u8 version  2 u16 faults (the device's latched fault bits)
 *   4 u32 periods     periods since the mode started
 *   8 u32 cycle_hz    rate of the cycle counts below [Hz]
 *  12 u32 cycles_last 16 u32 cycles_max  20 u32 cycles_mean   the period
 *                     interrupt's work, from the encoder sample to its end
 *                     [ticks] (a virtual plant's integration before it is
 *                     not counted: a board has none)
 *  24 u32 link_errors bad packets received (each resynchronised at a 0x00)
 *  28 u32 out_frames  valid OUT frames received
 *  32 u32 tx_dropped  bytes the device could not queue (TX ring full)
 *  36 u32 wd_trips    OUT-frame watchdog trips
 *  40 u32 stack_free  stack never used since boot [bytes]
 *  44 u16 wd_periods periods from the one that applied the last valid OUT
 *                    frame to the latest OUT-frame watchdog trip (0: none;
 *                    saturates at 65535): the trip's latency in periods
 *  46 u16 CRC
 */
#ifndef MW_RT_LINK_H
#define MW_RT_LINK_H

#include <stddef.h>
#include <stdint.h>
#include "frame.h"

#define MW_LINK_VERSION 1

/* message types (byte 0) */
#define MW_LINK_T_IN     0x4D   /* 'M' = MW_FRAME_MAGIC_IN */
#define MW_LINK_T_OUT    0x46   /* 'F' = MW_FRAME_MAGIC_OUT */
#define MW_LINK_T_HELLO  0x48   /* 'H' */
#define MW_LINK_T_IDENT  0x49   /* 'I' */
#define MW_LINK_T_PARAM  0x50   /* 'P' */
#define MW_LINK_T_ACK    0x41   /* 'A' */
#define MW_LINK_T_MODE   0x43   /* 'C' */
#define MW_LINK_T_TELEM  0x54   /* 'T' */
#define MW_LINK_T_TEST   0x58   /* 'X' */
#define MW_LINK_T_STATS  0x53   /* 'S' */

/* message sizes [bytes], CRC included */
#define MW_LINK_HELLO_LEN  8
#define MW_LINK_IDENT_LEN  64
#define MW_LINK_PARAM_LEN  296
#define MW_LINK_ACK_LEN    16
#define MW_LINK_MODE_LEN   10
#define MW_LINK_TELEM_LEN  36
#define MW_LINK_TEST_LEN   10
#define MW_LINK_STATS_LEN  48
#define MW_LINK_MAX_MSG    MW_LINK_PARAM_LEN
/* the most bytes a message of n >= 1 bytes takes on the wire: COBS adds at
 * most one byte per started 254, then the 0x00 delimiter */
#define MW_LINK_WIRE_LEN(n) ((n) + ((n) + 253) / 254 + 1)
#define MW_LINK_MAX_WIRE   MW_LINK_WIRE_LEN(MW_LINK_MAX_MSG)

#define MW_LINK_FW_LEN     24

/* IDENT caps */
#define MW_LINK_CAP_LAW       0x0001u  /* on-device-law mode (PARAM, MODE, TELEMETRY) */
#define MW_LINK_CAP_VIRTUAL   0x0002u  /* virtual plant: encoder and output are the library's plant model */
#define MW_LINK_CAP_TEST      0x0004u  /* TEST commands accepted */
#define MW_LINK_CAP_KNOWN     0x0007u

/* MODE */
#define MW_LINK_MODE_IO  0
#define MW_LINK_MODE_LAW 1

/* TEST */
#define MW_LINK_TEST_HANG 1
#define MW_LINK_TEST_ESTOP_ON  2
#define MW_LINK_TEST_ESTOP_OFF 3
#define MW_LINK_TEST_STATS     4
#define MW_LINK_TEST_KEY  0x474E4148u   /* "HANG" little-endian */

/* ACK result */
enum mw_link_ack_result {
    MW_LINK_ACK_OK = 0,
    MW_LINK_NACK_CRC,          /* PARAM set_crc does not match its bytes */
    MW_LINK_NACK_RANGE,        /* a field outside the device's range (detail: its offset) */
    MW_LINK_NACK_PERIOD,       /* PARAM T_us is not the device's law period */
    MW_LINK_NACK_FILTER,       /* the filter cannot be designed or is not stable */
    MW_LINK_NACK_STATE,        /* MODE: no accepted set with that id, or not now */
    MW_LINK_NACK_UNSUPPORTED,  /* message or mode this firmware does not have */
    MW_LINK_NACK_COUNT
};

typedef struct mw_link_hello {
    uint16_t nonce;
} mw_link_hello;

typedef struct mw_link_ident {
    uint8_t  version;          /* protocol version of the device */
    uint16_t nonce;
    uint32_t period_us;        /* I/O-mode period T [us] */
    uint32_t law_period_us;    /* on-device-law period [us], 0: none */
    double   delta_m;          /* encoder resolution [m/count] */
    uint32_t force_scale_un;   /* [uN per OUT force unit] */
    uint32_t watchdog_us;      /* OUT-frame watchdog timeout [us] */
    uint32_t caps;             /* MW_LINK_CAP_* */
    uint32_t build_id;
    char     fw_version[MW_LINK_FW_LEN + 1];   /* always NUL-terminated here */
} mw_link_ident;

typedef struct mw_link_param {
    uint16_t set_id;
    uint8_t  filter_kind, filter_order, renderer, n_sections;
    uint32_t T_us;             /* [us] */
    double   M;                /* [kg] */
    double   f0;               /* [Hz] */
    double   K, B;             /* [N/m], [N*s/m] */
    double   Mp, Kc, Bc;       /* [kg], [N/m], [N*s/m] */
    double   F_max;            /* [N] */
    double   x_min, x_max;     /* [m] */
    double   sos[4][6];
    uint32_t set_crc;          /* filled by the encoder; checked by mw_link_param_crc_ok */
} mw_link_param;

typedef struct mw_link_ack {
    uint16_t id;
    uint8_t  what;             /* the message type answered */
    uint8_t  result;           /* enum mw_link_ack_result */
    uint16_t detail;
    uint32_t set_crc;
} mw_link_ack;

typedef struct mw_link_mode {
    uint16_t set_id;
    uint8_t  mode;             /* MW_LINK_MODE_* */
    uint8_t  decim;
} mw_link_mode;

typedef struct mw_link_telem {
    uint16_t seq;
    uint32_t k;
    uint32_t t_us;             /* [us] */
    int32_t  counts;           /* [count] */
    int32_t  force_un;         /* [uN] */
    uint16_t status;           /* MW_IN_* */
    uint8_t  decim;
    uint8_t  law_status;
    int32_t  counts_min, counts_max;
    uint16_t out_seq;          /* the OUT frame whose force_un is in force_un (0: none) */
} mw_link_telem;

typedef struct mw_link_test {
    uint16_t command;          /* MW_LINK_TEST_* */
    uint32_t key;
} mw_link_test;

typedef struct mw_link_stats {
    uint16_t faults;
    uint32_t periods, cycle_hz, cycles_last, cycles_max, cycles_mean;  /* [ticks at cycle_hz] */
    uint32_t link_errors, out_frames, tx_dropped, wd_trips, stack_free; /* stack_free [bytes] */
    uint16_t wd_periods;       /* the latest watchdog trip's latency [periods] */
} mw_link_stats;

/* ---- COBS ------------------------------------------------------------ */

/* Encodes n >= 1 bytes as COBS followed by the 0x00 delimiter into out (cap
 * bytes, at least MW_LINK_WIRE_LEN(n)). Returns the bytes written (n + 2 for
 * n <= 254, at most MW_LINK_WIRE_LEN(n)), or 0 for n = 0, a NULL buffer or a
 * cap below MW_LINK_WIRE_LEN(n). */
size_t mw_link_cobs_encode(const uint8_t *in, size_t n, uint8_t *out, size_t cap);

/* ---- the streaming decoder ------------------------------------------- */

/* what mw_link_push / mw_link_feed report (negative: an error, counted) */
enum mw_link_event {
    MW_LINK_EV_NONE = 0,     /* need more bytes */
    MW_LINK_EV_MSG = 1,      /* a complete message: d->msg[0 .. d->msg_len) */
    MW_LINK_EV_COBS = -1,    /* the delimiter came inside a COBS block */
    MW_LINK_EV_OVERLONG = -2,/* more than MW_LINK_MAX_MSG bytes before a delimiter
                                (reported once; the rest up to the delimiter is dropped) */
    MW_LINK_EV_TYPE = -3,    /* unknown message type (byte 0) */
    MW_LINK_EV_LENGTH = -4,  /* a known type, but not its size (or no byte at all) */
    MW_LINK_EV_CRC = -5      /* CRC mismatch */
};

typedef struct mw_link_counters {
    uint64_t bytes;          /* bytes pushed */
    uint64_t msgs;           /* messages delivered (EV_MSG) */
    uint64_t empty;          /* empty packets (0x00 0x00): ignored, no error */
    uint64_t cobs, overlong, type, length, crc;   /* errors, one per bad packet */
} mw_link_counters;

/* Caller-owned state; zero it with mw_link_decoder_init before the first byte. */
typedef struct mw_link_decoder {
    uint8_t  msg[MW_LINK_MAX_MSG];  /* the packet being decoded; a delivered message */
    size_t   msg_len;               /* valid after EV_MSG until the next push */
    size_t   len;                   /* decoded bytes of the current packet */
    unsigned code;                  /* current COBS block code (0: at packet start) */
    unsigned left;                  /* data bytes left in the current block */
    int      raw;                   /* bytes of the current packet seen (0: none) */
    int      discard;               /* overlong: dropping up to the next delimiter */
    mw_link_counters c;
} mw_link_decoder;

void mw_link_decoder_init(mw_link_decoder *d);
/* One byte in: an mw_link_event. On EV_MSG, d->msg holds a message of known
 * type, its size, CRC checked (its version and fields are not: the message
 * parsers below do that); it stays valid until the next push. Each bad packet
 * gives exactly one error event and one count. */
int mw_link_push(mw_link_decoder *d, uint8_t byte);
/* Pushes bytes from buf until an event other than EV_NONE or the end of buf;
 * returns the bytes consumed and the event in *ev (EV_NONE: all consumed,
 * no event). Call again with buf + consumed for the rest. */
size_t mw_link_feed(mw_link_decoder *d, const uint8_t *buf, size_t len, int *ev);
/* Total errors counted (COBS, overlong, type, length, CRC). */
uint64_t mw_link_errors(const mw_link_counters *c);
/* Text for an mw_link_event; never NULL. */
const char *mw_link_event_str(int ev);
/* Size of a message type, 0 for an unknown type. */
size_t mw_link_msg_len(uint8_t type);

/* ---- messages -------------------------------------------------------- */

/* CRC-32/IEEE (reflected 0xEDB88320, init/xorout 0xFFFFFFFF). */
uint32_t mw_link_crc32(const uint8_t *buf, size_t len);

/* Encoders: write exactly the message's size (CRC included) to buf; the
 * PARAM encoder computes set_crc (written back into *p). */
void mw_link_encode_hello(const mw_link_hello *m, uint8_t buf[MW_LINK_HELLO_LEN]);
void mw_link_encode_ident(const mw_link_ident *m, uint8_t buf[MW_LINK_IDENT_LEN]);
void mw_link_encode_param(mw_link_param *m, uint8_t buf[MW_LINK_PARAM_LEN]);
void mw_link_encode_ack(const mw_link_ack *m, uint8_t buf[MW_LINK_ACK_LEN]);
void mw_link_encode_mode(const mw_link_mode *m, uint8_t buf[MW_LINK_MODE_LEN]);
void mw_link_encode_telem(const mw_link_telem *m, uint8_t buf[MW_LINK_TELEM_LEN]);
void mw_link_encode_test(const mw_link_test *m, uint8_t buf[MW_LINK_TEST_LEN]);
void mw_link_encode_stats(const mw_link_stats *m, uint8_t buf[MW_LINK_STATS_LEN]);

/* Parsers: 0 (MW_OK), or MW_EPROTO with *why (may be NULL) an
 * mw_frame_reject reason (rt/frame.h: SHORT/LONG = not the message's size,
 * MAGIC = another type, VERSION_BAD, CRC, RESERVED = a reserved field not
 * 0); *m is written only on success. Field values (a PARAM's ranges, a MODE's
 * mode) are the receiver's to judge, so that it can name the field in its
 * NACK. Any
 * buf (NULL with len 0 included) is safe. mw_link_parse_ident accepts any
 * version (its layout is frozen): the caller compares m->version. */
int mw_link_parse_hello(const uint8_t *buf, size_t len, mw_link_hello *m, int *why);
int mw_link_parse_ident(const uint8_t *buf, size_t len, mw_link_ident *m, int *why);
int mw_link_parse_param(const uint8_t *buf, size_t len, mw_link_param *m, int *why);
int mw_link_parse_ack(const uint8_t *buf, size_t len, mw_link_ack *m, int *why);
int mw_link_parse_mode(const uint8_t *buf, size_t len, mw_link_mode *m, int *why);
int mw_link_parse_telem(const uint8_t *buf, size_t len, mw_link_telem *m, int *why);
int mw_link_parse_test(const uint8_t *buf, size_t len, mw_link_test *m, int *why);
int mw_link_parse_stats(const uint8_t *buf, size_t len, mw_link_stats *m, int *why);
/* 1 when m->set_crc is the CRC-32 of the set's bytes 2..287 as parsed (the
 * device's own check of a PARAM); 0 otherwise. */
int mw_link_param_crc_ok(const mw_link_param *m);

/* Text for an mw_link_ack_result; never NULL. */
const char *mw_link_nack_str(int result);

#endif
