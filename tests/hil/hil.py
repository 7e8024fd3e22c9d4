# SPDX-License-Identifier: BSD-3-Clause
"""hil.py: the host side of the hardware-in-the-loop test (tests/hil/run_hil.py):
qemu's netduinoplus2 (an STM32F405) running the virtual-plant firmware, its
USART1 on a pty, and the messages of rt/link.h (COBS + 0x00 framing, the
frames of rt/frame.h), written here again from the header's tables in Python
(standard library only), so the test checks the C side against a second
implementation. A Proxy stands between the device's pty and a second pty
for the daemon: it records every device byte, and can corrupt or drop bytes."""
from __future__ import annotations

import atexit
import binascii
import os
import re
import select
import struct
import subprocess
import termios
import time
import tty

VERSION = 1
SIZES = {b"M"[0]: 16, b"F"[0]: 16, b"H"[0]: 8, b"I"[0]: 64, b"P"[0]: 296, b"A"[0]: 16,
         b"C"[0]: 10, b"T"[0]: 36, b"X"[0]: 10, b"S"[0]: 48}
AMP_ENABLED, ESTOP, FAULT = 1, 2, 4
OUT_AMP_ENABLE = 1
TEST_KEY = 0x474E4148
TEST_HANG, TEST_ESTOP_ON, TEST_ESTOP_OFF, TEST_STATS = 1, 2, 3, 4
MODE_IO, MODE_LAW = 0, 1


def crc16(data: bytes) -> int:
    """CRC-16/CCITT-FALSE: binascii's CRC-CCITT (poly 0x1021, MSB first) from 0xFFFF"""
    return binascii.crc_hqx(data, 0xFFFF)


def crc32(data: bytes) -> int:
    """CRC-32/IEEE (zlib's)"""
    return binascii.crc32(data) & 0xFFFFFFFF


assert crc16(b"123456789") == 0x29B1 and crc32(b"123456789") == 0xCBF43926


def seal(body: bytes) -> bytes:
    return body + struct.pack("<H", crc16(body))


def cobs(data: bytes) -> bytes:
    out, block = bytearray(), bytearray()
    for b in data:
        if b == 0:
            out += bytes([len(block) + 1]) + block
            block = bytearray()
        else:
            block.append(b)
            if len(block) == 254:
                out += bytes([255]) + block
                block = bytearray()
    out += bytes([len(block) + 1]) + block
    return bytes(out) + b"\x00"


def uncobs(pkt: bytes) -> bytes | None:
    out, i = bytearray(), 0
    while i < len(pkt):
        code = pkt[i]
        if code == 0 or i + code > len(pkt) + 0 and i + code - 1 > len(pkt):
            return None
        blk = pkt[i + 1:i + code]
        if len(blk) != code - 1:
            return None
        out += blk
        i += code
        if code != 255 and i < len(pkt):
            out.append(0)
    return bytes(out)


class Decoder:
    """the stream side: packets at each 0x00, counted as link.h counts them"""

    def __init__(self):
        self.buf = bytearray()
        self.msgs = 0
        self.errors = 0
        self.empty = 0

    def feed(self, data: bytes):
        out = []
        parts = bytes(data).split(b"\x00")
        parts[0] = bytes(self.buf) + parts[0]
        self.buf = bytearray(parts.pop())       # the unfinished packet
        for pkt in parts:
            if not pkt:
                self.empty += 1
                continue
            m = uncobs(pkt)
            if (m is None or not m or SIZES.get(m[0]) != len(m)
                    or struct.unpack_from("<H", m, len(m) - 2)[0] != crc16(m[:-2])):
                self.errors += 1
                continue
            self.msgs += 1
            out.append(m)
        return out


# ---- messages -------------------------------------------------------------
def out_frame(seq, force_un, flags, echo):
    return seal(struct.pack("<BBHiHHH", 0x46, 1, seq & 0xFFFF, force_un, flags, echo & 0xFFFF, 0))


def hello(nonce):
    return seal(struct.pack("<BBHH", 0x48, VERSION, nonce, 0))


def mode(m, set_id=0, decim=0):
    return seal(struct.pack("<BBHBBH", 0x43, VERSION, set_id, m, decim, 0))


def test(cmd):
    return seal(struct.pack("<BBHI", 0x58, VERSION, cmd, TEST_KEY))


def param(set_id, M, n, f0, T_us, F_max, renderer=0, K=0.0, B=0.0, Mp=0.0, Kc=0.0, Bc=0.0,
          x_min=0.0, x_max=0.0, kind=0, bad_crc=False):
    body = struct.pack("<BBHBBBBII", 0x50, VERSION, set_id, kind, n, renderer, 0, T_us, 0)
    body += struct.pack("<10d", M, f0, K, B, Mp, Kc, Bc, F_max, x_min, x_max) + bytes(8 * 24)
    c = crc32(body[2:288])
    if bad_crc:
        c ^= 1
    return seal(body + struct.pack("<IH", c, 0))


def parse(m: bytes) -> dict:
    t = chr(m[0])
    if t == "M":
        _, _, seq, counts, t_us, status, _ = struct.unpack("<BBHiIHH", m)
        return dict(type=t, seq=seq, counts=counts, t_us=t_us, status=status)
    if t == "F":
        _, _, seq, force, flags, echo, _, _ = struct.unpack("<BBHiHHHH", m)
        return dict(type=t, seq=seq, force_un=force, flags=flags, echo=echo)
    if t == "T":
        (_, _, seq, k, t_us, counts, force, status, decim, lst, cmin, cmax, out_seq, _) = \
            struct.unpack("<BBHIIiiHBBiiHH", m)
        return dict(type=t, seq=seq, k=k, t_us=t_us, counts=counts, force_un=force, out_seq=out_seq,
                    status=status, decim=decim, law_status=lst, cmin=cmin, cmax=cmax)
    if t == "P":
        _, _, set_id, kind, n, renderer, _, T_us, _ = struct.unpack_from("<BBHBBBBII", m)
        M, f0, K, B, Mp, Kc, Bc, F_max, x_min, x_max = struct.unpack_from("<10d", m, 16)
        return dict(type=t, set_id=set_id, filter_kind=kind, n=n, renderer=renderer, T_us=T_us, M=M, f0=f0,
                    F_max=F_max, x_min=x_min, x_max=x_max, set_crc=struct.unpack_from("<I", m, 288)[0])
    if t == "C":
        _, _, set_id, md, decim, _, _ = struct.unpack("<BBHBBHH", m)
        return dict(type=t, set_id=set_id, mode=md, decim=decim)
    if t == "A":
        _, _, ident, what, result, detail, crc, _, _ = struct.unpack("<BBHBBHIHH", m)
        return dict(type=t, id=ident, what=chr(what), result=result, detail=detail, set_crc=crc)
    if t == "I":
        v = struct.unpack_from("<BBHIIdIIII", m)
        fw = m[36:60].rstrip(b"\x00").decode()
        return dict(type=t, version=v[1], nonce=v[2], period_us=v[3], law_period_us=v[4],
                    delta_m=v[5], force_scale_un=v[6], watchdog_us=v[7], caps=v[8],
                    build_id=v[9], fw_version=fw)
    if t == "S":
        v = struct.unpack("<BBH10IHH", m)
        names = ("periods", "cycle_hz", "cycles_last", "cycles_max", "cycles_mean",
                 "link_errors", "out_frames", "tx_dropped", "wd_trips", "stack_free", "wd_periods")
        d = dict(type=t, faults=v[2])
        d.update(zip(names, v[3:14]))
        return d
    return dict(type=t)


# ---- qemu -----------------------------------------------------------------
def raw(fd):
    tty.setraw(fd)
    a = termios.tcgetattr(fd)
    a[3] &= ~termios.ECHO
    termios.tcsetattr(fd, termios.TCSANOW, a)


class Qemu:
    """qemu-system-arm -M netduinoplus2 with USART1 (serial0) on a pty.
    icount: -icount shift=0,sleep=off: guest time is the instruction count
    (1 ns each; a TIM2 tick at 1 GHz is one guest instruction) and an idle
    guest skips ahead to its next timer, so it runs as fast as qemu can,
    unrelated to the host's clock. Without it, the guest's clock is the
    host's, and a loaded host delays and drops its timer events."""

    def __init__(self, qemu, image, icount=None):
        cmd = [qemu, "-M", "netduinoplus2", "-nographic", "-monitor", "none",
               "-serial", "pty", "-kernel", image]
        if icount:
            cmd += ["-icount", icount]
        self.p = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE)
        atexit.register(self.close)       # never leave a qemu behind
        path, t0, err = None, time.monotonic(), b""
        os.set_blocking(self.p.stderr.fileno(), False)
        os.set_blocking(self.p.stdout.fileno(), False)
        while path is None and time.monotonic() - t0 < 20:
            for f in (self.p.stderr, self.p.stdout):
                try:
                    chunk = f.read()
                except (BlockingIOError, TypeError):
                    chunk = None
                if chunk:
                    err += chunk
            m = re.search(rb"(/dev/pts/\d+)", err)
            if m:
                path = m.group(1).decode()
            elif self.p.poll() is not None:
                break
            else:
                time.sleep(0.02)
        if path is None:
            self.close()
            raise RuntimeError("qemu gave no pty: " + err.decode(errors="replace"))
        self.path = path
        self.fd = os.open(path, os.O_RDWR | os.O_NOCTTY)
        raw(self.fd)

    def close(self):
        if getattr(self, "fd", None) is not None:
            os.close(self.fd)
            self.fd = None
        if self.p.poll() is None:
            self.p.kill()
            self.p.wait()


class Link:
    """a direct host on the device's pty: send messages, collect them"""

    def __init__(self, fd):
        self.fd = fd
        self.dec = Decoder()
        self.rx = []

    def send(self, msg: bytes):
        data = cobs(msg)
        while data:
            n = os.write(self.fd, data)
            data = data[n:]

    def poll(self, timeout=0.0):
        r, _, _ = select.select([self.fd], [], [], timeout)
        if not r:
            return []
        try:
            data = os.read(self.fd, 65536)
        except OSError:
            return []
        return [parse(m) for m in self.dec.feed(data)]

    def wait(self, pred, timeout=10.0, keep=None):
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            for m in self.poll(0.05):
                if keep is not None:
                    keep.append(m)
                if pred(m):
                    return m
        return None
