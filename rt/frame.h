/* SPDX-License-Identifier: BSD-3-Clause */
/* frame.h: the mwidth-rtd USB vendor protocol, version 1 (all fields little-endian).
 *
 * The device is one vendor-class interface (class 0xFF) with an interrupt IN
 * endpoint (device -> host, encoder frames) and an interrupt OUT endpoint
 * (host -> device, force commands), both 16-byte packets; bInterval 1 (1 ms
 * at full speed, 125 us at high speed). One IN frame per period T; the host
 * answers each with one OUT frame.
 *
 * IN  (encoder frame, 16 bytes)              OUT (command frame, 16 bytes)
 *  0  u8  magic 0x4D ('M')                   0  u8  magic 0x46 ('F')
 *  1  u8  version 1                          1  u8  version 1
 *  2  u16 seq   (+1 per frame, wraps)        2  u16 seq   (host counter, wraps)
 *  4  i32 encoder counts [count]             4  i32 force command [uN] (F_act, eq. 40 sign)
 *  8  u32 device time [us] (wraps)           8  u16 flags (MW_OUT_AMP_ENABLE)
 * 12  u16 status (MW_IN_* bits)             10  u16 echo: seq of the IN frame answered
 * 14  u16 CRC-16/CCITT-FALSE of bytes 0..13 12  u16 reserved, 0
 *                                           14  u16 CRC-16/CCITT-FALSE of bytes 0..13
 *
 * CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF, no reflection, no xorout;
 * check value of "123456789" is 0x29B1.
 *
 * What the host checks (rt/safety.h): seq advances by exactly 1 per device
 * period (a gap is counted as lost frames, more than safety.max_lost_frames
 * in one gap, a step back or a reused number is a fault; the very same frame
 * again is a repeat); the device time of consecutive frames is k*T apart
 * within safety.frame_dt_tol_us (k = seq advance); MW_IN_AMP_ENABLED equals
 * the last command's MW_OUT_AMP_ENABLE within one frame.
 *
 * What the device must do (the host cannot do it when it is gone):
 *  - seq: +1 for every frame it produces, even one the host will miss; t_us:
 *    its own free-running clock at the moment the encoder was sampled.
 *  - MW_IN_AMP_ENABLED: the real state of its output stage, not an echo.
 *  - Output stage: applies force_un only while the last valid OUT frame
 *    (magic, version, CRC, reserved bits) had MW_OUT_AMP_ENABLE; zero force
 *    and amplifier disabled otherwise. A malformed OUT frame changes nothing.
 *  - Watchdog: when no valid OUT frame has arrived for its timeout, it zeroes
 *    the force and disables the amplifier by itself, and keeps them so until
 *    a valid OUT frame with MW_OUT_AMP_ENABLE arrives. The timeout must be
 *    longer than the host's worst cycle (usb.timeout_ms plus one period) and
 *    short against the mechanics: a few periods, at most a few tens of
 *    milliseconds at 1 kHz. This is what stops the force when the host dies
 *    (SIGKILL, kernel panic, cable pulled): the daemon's own safe stop never
 *    runs then. tests/rt/test_rt_usb.c emulates this watchdog and kills the
 *    daemon to check it.
 *  - Amplifier enable fails safe: the enable signal is driven active only by
 *    running firmware (a held-inactive default, pull resistor to the disabled
 *    level, no latch), so a firmware reset, brown-out or crash disables the
 *    amplifier, and a configured GPIO enable line (gpio.amp_line) in series
 *    is the host's independent second path.
 *
 * Dependency-free (no libusb): also built into the fuzz targets. */
#ifndef MW_RT_FRAME_H
#define MW_RT_FRAME_H

#include <stddef.h>
#include <stdint.h>

#define MW_FRAME_LEN      16
#define MW_FRAME_VERSION  1
#define MW_FRAME_MAGIC_IN  0x4D
#define MW_FRAME_MAGIC_OUT 0x46

/* IN status bits */
#define MW_IN_AMP_ENABLED 0x0001u  /* the device's output stage is enabled */
#define MW_IN_ESTOP       0x0002u  /* the device's own e-stop input is asserted */
#define MW_IN_FAULT       0x0004u  /* device-side fault (over-current, over-temperature) */
#define MW_IN_KNOWN       0x0007u  /* any other bit set is a protocol error */

/* OUT flags */
#define MW_OUT_AMP_ENABLE 0x0001u

/* force command range: int32 micro-newtons */
#define MW_FORCE_UN_PER_N 1e6

typedef struct mw_frame_in {
    uint16_t seq;
    int32_t  counts;      /* encoder counts [count] */
    uint32_t t_us;        /* device clock [us] */
    uint16_t status;      /* MW_IN_* */
} mw_frame_in;

typedef struct mw_frame_out {
    uint16_t seq;
    int32_t  force_un;    /* actuator force command [uN] */
    uint16_t flags;       /* MW_OUT_* */
    uint16_t echo_seq;    /* seq of the IN frame this command answers */
} mw_frame_out;

/* why a frame was rejected (second output of the parsers) */
enum mw_frame_reject {
    MW_FRAME_OK = 0,
    MW_FRAME_SHORT,       /* fewer than 16 bytes */
    MW_FRAME_LONG,        /* more than 16 bytes */
    MW_FRAME_MAGIC,       /* wrong first byte */
    MW_FRAME_VERSION_BAD, /* unsupported version */
    MW_FRAME_CRC,         /* CRC mismatch */
    MW_FRAME_RESERVED     /* reserved field or unknown status bit set */
};

/* CRC-16/CCITT-FALSE over len bytes. */
uint16_t mw_crc16(const uint8_t *buf, size_t len);

/* The single parser of IN frames: MW_OK, or MW_EPROTO with *why (may be NULL)
 * set to the mw_frame_reject reason; *out is written only on MW_OK. Any buf
 * (NULL with len 0 included) is safe. */
int mw_frame_parse_in(const uint8_t *buf, size_t len, mw_frame_in *out, int *why);
/* The single parser of OUT frames (device side, emulator, tests). */
int mw_frame_parse_out(const uint8_t *buf, size_t len, mw_frame_out *out, int *why);
/* Encoders: write exactly MW_FRAME_LEN bytes. */
void mw_frame_encode_in(const mw_frame_in *f, uint8_t buf[MW_FRAME_LEN]);
void mw_frame_encode_out(const mw_frame_out *f, uint8_t buf[MW_FRAME_LEN]);
/* Force [N] -> int32 uN, rounded, saturated; non-finite -> 0. */
int32_t mw_force_to_un(double force_n);
/* Text for an mw_frame_reject value; never NULL. */
const char *mw_frame_reject_str(int why);

#endif
