#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""run_hil.py: `make check-hil`, the reference firmware end to end in qemu.

qemu-system-arm -M netduinoplus2 (an STM32F405) runs the virtual-plant image
(build/firmware/virtual/mwidth-fw.elf); its USART1 is a pty. Each case boots
a fresh MCU:

  io       I/O mode at 1 kHz with the real daemon, build/mwidth-rtd --backend
           serial, through a Proxy (a second pty), running a chirp of 20 s of
           device time: every IN frame the device sent is accounted for (seen
           by the proxy, contiguous seq, answered or counted lost by the
           daemon), and the frame timing qemu gives the host is measured
  law      on-device law at 10 kHz, one TELEMETRY record per period: the
           firmware's commanded forces equal the host library's law on the
           same counts (replay.c), to the micro-newton of the protocol, for
           every sample; and a run with decim 10 gives records at 1 kHz of
           device time
  watchdog the daemon killed (SIGKILL) mid-run: the output goes off within
           the watchdog timeout (+ one period) of device time after the period
           that applied the last OUT frame (the firmware's STATS count, and
           the frames agree: the first IN frame with the output off is that
           many periods after a period later than the frame the OUT answers)
  link     bytes dropped and corrupted between a host and the device: every
           bad packet is counted and resynchronised, every OUT frame received
           or destroyed, and beyond the firmware's limit the link is a fault
           (zero force, amplifier off)
  link_rtd the same with the daemon, 8 bytes flipped each way during a
           run: the daemon and the device each count one bad packet per
           damaged byte, no fault, every frame answered or counted lost
  law_rtd  the daemon in on-device-law mode (serial.mode = law): an M the
           gate refuses at the device's T = 100 us is refused before any
           PARAM reaches the device; a set the firmware NACKs is refused
           with one line naming the key, no MODE sent; a run's logged forces equal the host
           library's law on the logged counts (replay.c) plus the OUT frames'
           exogenous force, and every TELEMETRY record the device sent (10 kHz,
           decim 1) is logged or counted lost
  param    PARAM sets the firmware must refuse (range, CRC, period): NACKed
           with the reason and never applied (telemetry keeps the old set)
  estop    the e-stop input: zero force and MW_IN_ESTOP in the same period
  hang     TEST HANG: the watchdog resets the MCU (qemu has no IWDG: the
           firmware's SysTick stand-in, board.c), which boots with the
           amplifier disabled and a latched fault until the host re-arms it
  cycles   instructions per period in both modes under -icount shift=0 (the
           period's work: the virtual plant's integration before it is not
           counted, a board has none), within the period at 168 MHz

Tolerances for qemu (not real-time) live here, never in the daemon's
defaults. Standard library only. Prints one line per case and exits 1 if any
failed."""
from __future__ import annotations

import argparse
import json
import os
import re
import signal
import struct
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import hil  # noqa: E402

T_IO_US = 1000
T_LAW_US = 100
DELTA = 52.5e-6              # the Phantom-l2 encoder [m/count] (hw_plant.c)
# fw.c FW_LINK_ERR_LIMIT: more bad packets than this in a window of 1 s of
# device time latch the link fault. An OUT frame is 18 bytes on the wire, so
# at 1 kHz a byte error rate of 1 in 360 reaches it; the light damage of the
# link cases stays at about a third of it (flips and drops together)
LINK_ERR_LIMIT = 50
LIGHT_FLIP, LIGHT_DROP = 1500, 3001
WATCHDOG_US = 250000         # the virtual variant's OUT-frame watchdog (fw.c), also in IDENT


class Proxy(threading.Thread):
    """device pty <-> a new pty for the host; records both directions and
    injects byte errors into the host -> device direction on request"""

    def __init__(self, dev_fd):
        super().__init__(daemon=True)
        self.dev = dev_fd
        self.master, self.slave = os.openpty()
        hil.raw(self.slave)
        hil.raw(self.master)
        self.path = os.ttyname(self.slave)
        self.from_dev = hil.Decoder()
        self.from_host = hil.Decoder()
        self.dev_msgs = []        # (wall time, parsed message)
        self.host_msgs = []
        self.lock = threading.Lock()
        self.stop = False
        self.to_dev, self.to_host = b"", b""
        os.set_blocking(self.dev, False)
        os.set_blocking(self.master, False)
        self.corrupt_every = 0    # flip a bit in every n-th host byte (0: none)
        self.dev_corrupt_every = 0  # the same for the device's bytes
        self.dev_nbytes = 0
        self.dev_injected = 0
        self.drop_every = 0       # drop every n-th host byte (0: none)
        self.nbytes = 0
        self.injected = 0

    def run(self):
        """never blocks on a write: qemu's vCPU blocks (holding its lock) on a
        full pty until it is read, so a proxy blocked writing to the device
        would stop reading it, a deadlock; bytes wait in to_dev / to_host"""
        import select
        while not self.stop:
            wr = ([self.dev] if self.to_dev else []) + ([self.master] if self.to_host else [])
            try:
                r, w, _ = select.select([self.dev, self.master], wr, [], 0.05)
            except (OSError, ValueError):
                return
            now = time.monotonic()
            if self.dev in w:
                self.to_dev = self.to_dev[self._write(self.dev, self.to_dev):]
            if self.master in w:
                self.to_host = self.to_host[self._write(self.master, self.to_host):]
            if self.dev in r:
                try:
                    data = os.read(self.dev, 65536)
                except OSError:
                    data = b""
                if data:
                    msgs = self.from_dev.feed(data)    # what the device sent, undamaged
                    if self.dev_corrupt_every:
                        out = bytearray(data)
                        for i in range(len(out)):
                            self.dev_nbytes += 1
                            if self.dev_nbytes % self.dev_corrupt_every == 0:
                                out[i] ^= 0x04
                                self.dev_injected += 1
                        data = bytes(out)
                    self.to_host += data
                    with self.lock:
                        self.dev_msgs += [(now, hil.parse(m)) for m in msgs]
            if self.master in r:
                try:
                    data = os.read(self.master, 65536)
                except OSError:
                    data = b""
                if data:
                    msgs = self.from_host.feed(data)
                    with self.lock:
                        self.host_msgs += [(now, hil.parse(m)) for m in msgs]
                    out = bytearray()
                    for b in data:
                        self.nbytes += 1
                        if self.drop_every and self.nbytes % self.drop_every == 0:
                            self.injected += 1
                            continue
                        if self.corrupt_every and self.nbytes % self.corrupt_every == 0:
                            b ^= 0x10
                            self.injected += 1
                        out.append(b)
                    self.to_dev += bytes(out)

    @staticmethod
    def _write(fd, data):
        try:
            return os.write(fd, data)
        except BlockingIOError:
            return 0
        except OSError:       # no reader (the host closed its side): dropped
            return len(data)

    def close(self):
        self.stop = True
        self.join(1)
        os.set_blocking(self.dev, True)
        os.close(self.master)
        os.close(self.slave)


class Case:
    def __init__(self, name):
        self.name = name
        self.errors = []
        self.facts = {}

    def check(self, ok, what):
        if not ok:
            self.errors.append(what)
        return ok


# -icount shift=0 (one instruction per ns of guest time): sleep=on keeps the
# guest's clock from running ahead of the host's when it idles, as a device
# would (the cases with a host in the loop); sleep=off lets an idle guest skip
# to its next timer, as fast as qemu runs (the law case: the host reads the
# records at its own pace, and qemu's USART blocks on a full pty)
ICOUNT = "shift=0,sleep=on"
ICOUNT_FAST = "shift=0,sleep=off"


def boot(args, icount=ICOUNT):
    """a fresh MCU; returns once the device has answered a HELLO (qemu's pty
    reads its input only after it has polled the other side as connected,
    up to a second after the open)"""
    q = hil.Qemu(args.qemu, args.image, icount=icount)
    link = hil.Link(q.fd)
    ident, nonce, t0 = None, 100, time.monotonic()
    while ident is None and time.monotonic() - t0 < 20:
        nonce += 1
        link.send(hil.hello(nonce))
        ident = link.wait(lambda m, n=nonce: m["type"] == "I" and m["nonce"] == n, 0.3)
    return q, link, ident


def stats(link, timeout=5):
    link.send(hil.test(hil.TEST_STATS))
    return link.wait(lambda m: m["type"] == "S", timeout)


def host_io(link, seconds, force_un=lambda k: 0, enable=True, keep=None):
    """a host in Python doing the daemon's part: it answers the newest IN frame
    of each read, as the daemon's serial backend does (qemu runs the device
    faster than this host answers: answering each frame would queue up)"""
    t0 = time.monotonic()
    n = 0
    while time.monotonic() - t0 < seconds:
        msgs = link.poll(0.02)
        if keep is not None:
            keep.extend(msgs)
        ins = [m for m in msgs if m["type"] == "M"]
        if ins:
            link.send(hil.out_frame(n, force_un(n), hil.OUT_AMP_ENABLE if enable else 0, ins[-1]["seq"]))
            n += 1
    return n


# ---- I/O mode with the daemon ------------------------------------------------
RTD_TOL = ["--set", "daemon.overrun_fault_us=10000000", "--set", "daemon.overrun_max_consecutive=1000000",
           "--set", "daemon.dma_latency=false",
           # qemu delivers the frames in bursts: the daemon takes the newest and
           # counts the ones it skipped as lost (all accounted for below); a
           # cycle waits at most serial.wait_us = T/2 for a frame, then repeats
           "--set", "safety.max_lost_frames=200", "--set", "safety.stale_frames=1000"]


def case_io(args, case):
    q, link, ident = boot(args)
    try:
        case.check(ident is not None and ident["period_us"] == T_IO_US, f"IDENT {ident}")
        proxy = Proxy(q.fd)
        proxy.start()
        with tempfile.TemporaryDirectory() as d:
            js, log = Path(d) / "run.json", Path(d) / "log.csv"
            dur = args.io_seconds
            cmd = [args.rtd, "--backend", "serial", "--set", f"serial.path={proxy.path}",
                   "--period-us", str(T_IO_US), "--duration", str(dur), "-M", "0.02",
                   # 0.2 N from 2 Hz up: a few cm of motion, inside the
                   # firmware's own workspace of +-0.1 m
                   "--experiment", "chirp", "--set", "experiment.amplitude=0.2",
                   "--set", "experiment.start_s=0.2", "--set", f"experiment.chirp_duration_s={dur - 0.5}",
                   "--set", "experiment.chirp_f1=2", "--set", "experiment.chirp_f2=10",
                   "--json", str(js), "--log", str(log), *RTD_TOL]
            w0 = time.monotonic()
            r = subprocess.run(cmd, capture_output=True, text=True, timeout=dur * 12 + 60)
            wall = time.monotonic() - w0
            time.sleep(0.2)
            case.check(r.returncode == 0, f"mwidth-rtd exit {r.returncode}: {r.stderr.strip()[-400:]}")
            res = json.loads(js.read_text()) if js.exists() else {}
        proxy.close()
        with proxy.lock:
            ins = [(t, m) for t, m in proxy.dev_msgs if m["type"] == "M"]
            outs = [m for _, m in proxy.host_msgs if m["type"] == "F"]
        # the run: from the first frame the daemon answered to its last
        if not case.check(len(outs) > 0, "the daemon sent no OUT frame"):
            return
        first, last = outs[0]["echo"], outs[-1]["echo"]
        run = [(t, m) for t, m in ins if first <= m["seq"] <= last]
        seqs = [m["seq"] for _, m in run]
        n = last - first + 1
        case.check(seqs == list(range(first, last + 1)), "IN frames missing or out of order at the proxy")
        dev_s = (run[-1][1]["t_us"] - run[0][1]["t_us"]) * 1e-6 if run else 0
        # the daemon's cycles run on the host's clock (a cycle without a new
        # frame is a counted repeat) and qemu's device runs slower than real
        # time: a run of `dur` host seconds covers the device time qemu gives
        # it (4.7 s measured on a loaded 2-core host), each frame accounted for
        case.check(dev_s >= 0.5, f"device time of the run {dev_s:.2f} s < 0.5 s")
        dt_ok = all(b[1]["t_us"] - a[1]["t_us"] == T_IO_US for a, b in zip(run, run[1:]))
        case.check(dt_ok, "device time not T apart for consecutive frames")
        answered = len({o["echo"] for o in outs})
        lost = res.get("frames_lost", -1)
        case.check(answered + lost == n or answered + lost == n - 1,
                   f"frames: {n} sent, {answered} answered + {lost} lost by the daemon")
        gaps = sorted(b[0] - a[0] for a, b in zip(run, run[1:]))
        amp = sum(1 for _, m in run if m["status"] & hil.AMP_ENABLED)
        case.facts.update(frames=n, device_s=round(dev_s, 3), wall_s=round(wall, 2),
                          answered=answered, daemon_lost=lost, amp_enabled_frames=amp,
                          arrival_gap_ms_p50=round(gaps[len(gaps) // 2] * 1e3, 3) if gaps else None,
                          arrival_gap_ms_p99=round(gaps[len(gaps) * 99 // 100] * 1e3, 3) if gaps else None,
                          arrival_gap_ms_max=round(gaps[-1] * 1e3, 3) if gaps else None,
                          counts_range=[min(m["counts"] for _, m in run), max(m["counts"] for _, m in run)])
        case.check(amp > 0.9 * n, f"amplifier enabled in {amp} of {n} frames")
    finally:
        q.close()


def case_io_python(args, case):
    """the same contract without the daemon (when it is not built)"""
    q, link, ident = boot(args)
    try:
        got = []
        host_io(link, args.io_seconds, force_un=lambda k: int(3e5 * ((k // 500) % 2 * 2 - 1)), keep=got)
        ins = [m for m in got if m["type"] == "M"]
        seqs = [m["seq"] for m in ins]
        case.check(all((b - a) & 0xFFFF == 1 for a, b in zip(seqs, seqs[1:])), "IN seq gap")
        case.facts.update(frames=len(ins))
    finally:
        q.close()


# ---- on-device law --------------------------------------------------------
LAW = dict(M=0.05, n=2, f0=25.0, F_max=5.0)


def start_law(link, set_id, decim, case):
    link.send(hil.param(set_id, LAW["M"], LAW["n"], LAW["f0"], T_LAW_US, LAW["F_max"]))
    a = link.wait(lambda m: m["type"] == "A" and m["what"] == "P", 5)
    case.check(a is not None and a["result"] == 0, f"PARAM not accepted: {a}")
    link.send(hil.mode(hil.MODE_LAW, set_id, decim))
    a = link.wait(lambda m: m["type"] == "A" and m["what"] == "C", 5)
    case.check(a is not None and a["result"] == 0, f"MODE not accepted: {a}")
    return a


def run_law(link, seconds, exo, keep):
    """host side in law mode: an OUT frame (enable + exogenous force) per 10 records"""
    t0 = time.monotonic()
    n = 0
    sent = []
    while time.monotonic() - t0 < seconds:
        for m in link.poll(0.02):
            keep.append(m)
            if m["type"] == "T" and m["seq"] % 10 == 0:
                f = exo(n)
                sent.append(f)
                link.send(hil.out_frame(n, f, hil.OUT_AMP_ENABLE, m["seq"]))
                n += 1
    return sent


def case_law(args, case):
    q, link, ident = boot(args, ICOUNT_FAST)
    try:
        start_law(link, 7, 1, case)
        got = []
        # a square-wave exogenous force moves the plant; its values are all
        # distinct, so that which one the device added is known
        sent = run_law(link, args.law_seconds, lambda k: 1000000 + 7 * k if (k // 30) % 2 else -1000000 - 7 * k, got)
        tel = [m for m in got if m["type"] == "T"]
        ks = [m["k"] for m in tel]
        case.check(len(tel) > 0 and ks == list(range(1, len(tel) + 1)), "TELEMETRY records missing")
        counts = [m["counts"] for m in tel]
        rep = subprocess.run([args.replay], input=f"{LAW['M']!r} {LAW['n']} {LAW['f0']!r} {T_LAW_US} "
                             f"{LAW['F_max']!r} {DELTA!r}\n" + "\n".join(map(str, counts)) + "\n",
                             capture_output=True, text=True, check=True)
        host = [int(x) for x in rep.stdout.split()]
        # device force = law force + the exogenous force of the last OUT frame
        # (0 before the first); walk the sent values in order
        j, mism, law_nonzero = -1, 0, 0
        for dev, h, m in zip([m["force_un"] for m in tel], host, tel):
            if not m["status"] & hil.AMP_ENABLED:
                mism += dev != 0
                continue
            law_nonzero += h != 0
            exo = dev - h
            if j >= 0 and exo == sent[j]:
                continue
            while j + 1 < len(sent) and sent[j + 1] != exo:
                j += 1
            if j + 1 < len(sent) and sent[j + 1] == exo:
                j += 1
            else:
                mism += 1
        moved = max(counts) - min(counts) if counts else 0
        case.check(mism == 0, f"{mism} of {len(tel)} forces differ from the host law")
        case.check(moved > 50 and law_nonzero > len(tel) // 2,
                   f"the plant barely moved ({moved} counts, {law_nonzero} nonzero law forces)")
        case.facts.update(samples=len(tel), device_s=len(tel) * T_LAW_US * 1e-6, moved_counts=moved,
                          law_nonzero=law_nonzero, mismatches=mism)
        # decimated telemetry: 1 kHz records of device time
        link.send(hil.mode(hil.MODE_LAW, 7, 10))
        a = link.wait(lambda m: m["type"] == "A" and m["what"] == "C", 5)
        got = []
        run_law(link, 1.0, lambda k: 0, got)
        tel = [m for m in got if m["type"] == "T" and m["decim"] == 10]
        dts = {b["t_us"] - a["t_us"] for a, b in zip(tel, tel[1:])}
        case.check(a is not None and a["result"] == 0 and len(tel) > 10 and dts == {1000},
                   f"decim 10: {len(tel)} records, spacing {sorted(dts)[:5]} us")
        case.facts.update(decim10_records=len(tel))
    finally:
        q.close()


# ---- on-device law with the daemon ------------------------------------------
REC_DEVICE = 0x20            # the log row's force is the device's (rt/ring.h MW_REC_DEVICE)
M_GATE_REFUSED = 20.0        # beyond the gate's stable range at T = 100 us (about 8 kg for this law)
M_ONLY_AT_LAW_T = 1.0        # inside it at 100 us, outside it at 1 ms (about 0.86 kg)


# the daemon's tolerances for qemu in law mode: the records come in bursts,
# each checked against the device's own clock
LAW_RTD_TOL = ["--set", "daemon.overrun_fault_us=10000000", "--set", "daemon.overrun_max_consecutive=1000000",
               "--set", "daemon.dma_latency=false", "--set", "safety.max_lost_frames=200",
               "--set", "safety.stale_frames=1000",
               # decim 1: a record every 100 us, the tolerance below half of it
               "--set", "safety.frame_dt_tol_us=20"]


def law_rtd_cmd(args, path, M, extra=()):
    # serial.law_period_us left at 0: the daemon reads the device's T from its
    # IDENT and runs the gate at it
    return [args.rtd, "--backend", "serial", "--set", f"serial.path={path}", "--set", "serial.mode=law",
            "--period-us", str(T_IO_US), "-M", repr(M),
            "--set", f"law.n={LAW['n']}", "--set", f"law.f0={LAW['f0']!r}", "--set", f"law.F_max={LAW['F_max']!r}",
            "--set", f"safety.force_limit={LAW['F_max']!r}",
            *LAW_RTD_TOL, *extra]


def log_fields(path):
    """the daemon's CSV log: the fields of each data row"""
    return [line.split(",") for line in Path(path).read_text().splitlines() if line and line[0].isdigit()]


def read_log(path):
    """the daemon's CSV log: (cycle, F_e [uN], counts, flags) per data row"""
    return [(int(v[0]), round(float(v[3]) * 1e6), int(v[7]), int(v[10])) for v in log_fields(path)]


def read_law_share(path):
    """the daemon's CSV log: cycle -> the law's share F [uN] it supervised"""
    return {int(v[0]): round(float(v[4]) * 1e6) for v in log_fields(path)}


def case_law_rtd(args, case):
    """the daemon in on-device-law mode: the gate at the device's T refuses
    before any PARAM; an accepted run logs the device's forces, which equal
    the host library's law on the logged counts, and accounts for every
    TELEMETRY record the device sent"""
    if not case.check(args.rtd, "needs --rtd"):
        return
    # the gate's T is the device's: M = 1 kg is refused at 1 ms, accepted at 100 us
    dry = [args.rtd, "--dry-run", "--backend", "serial", "-M", repr(M_ONLY_AT_LAW_T),
           "--set", f"law.f0={LAW['f0']!r}"]
    io_dry = subprocess.run(dry, capture_output=True, text=True, timeout=60)
    law_dry = subprocess.run(dry + ["--set", "serial.mode=law", "--set", f"serial.law_period_us={T_LAW_US}"],
                             capture_output=True, text=True, timeout=60)
    case.check(io_dry.returncode == 2 and law_dry.returncode == 0,
               f"M = {M_ONLY_AT_LAW_T} kg: dry run exit {io_dry.returncode} at T = 1 ms (want 2), "
               f"{law_dry.returncode} in law mode at T = 100 us (want 0)")
    q, link, ident = boot(args)
    try:
        case.check(ident is not None and ident["law_period_us"] == T_LAW_US and ident["caps"] & 1,
                   f"IDENT {ident}")
        proxy = Proxy(q.fd)
        proxy.start()
        # 1. refused by the gate at the T the device's IDENT gives: one line,
        # exit 2, no PARAM or MODE reaches the device (only the HELLO)
        r = subprocess.run(law_rtd_cmd(args, proxy.path, M_GATE_REFUSED, ["--duration", "2"]),
                           capture_output=True, text=True, timeout=120)
        time.sleep(0.3)
        with proxy.lock:
            seen = [m["type"] for _, m in proxy.host_msgs]
        lines = [x for x in r.stderr.splitlines() if "refused" in x]
        case.check(r.returncode == 2 and len(lines) == 1 and "outside the allowed range" in lines[0],
                   f"M = {M_GATE_REFUSED}: exit {r.returncode}, stderr {r.stderr.strip()[-300:]}")
        case.check("P" not in seen and "C" not in seen and "F" not in seen,
                   f"the refused run sent {sorted(set(seen))} to the device")
        case.check("law period T = 100 us (its IDENT)" in r.stderr, "the daemon did not report the device's T")
        case.facts.update(refused_M=M_GATE_REFUSED, refused_line=lines[0][:160] if lines else None,
                          refused_host_msgs=len(seen))
        # 2. a set the gate accepts and the firmware refuses (a workspace that
        # does not hold the start): the NACK is one line naming the key, exit
        # 2, and no MODE follows
        n0 = len(proxy.host_msgs)
        r = subprocess.run(law_rtd_cmd(args, proxy.path, LAW["M"], ["--duration", "2", "--set", "serial.x_min=0.05",
                                                                     "--set", "serial.x_max=0.1"]),
                           capture_output=True, text=True, timeout=120)
        time.sleep(0.3)
        with proxy.lock:
            seen = [m["type"] for _, m in proxy.host_msgs[n0:]]
        lines = [x for x in r.stderr.splitlines() if "refused" in x]
        case.check(r.returncode == 2 and len(lines) == 1 and "the device refused the parameter set" in lines[0]
                   and "serial.x_min" in lines[0], f"NACK: exit {r.returncode}, stderr {r.stderr.strip()[-300:]}")
        case.check(seen.count("P") == 1 and "C" not in seen, f"NACK: the daemon sent {seen}")
        case.facts.update(nack_line=lines[0][:200] if lines else None)
        n0 = len(proxy.host_msgs)
        # 3. a run: decim 1 (every law period logged, for the replay), a chirp moving the plant
        with tempfile.TemporaryDirectory() as d:
            js, log = Path(d) / "run.json", Path(d) / "log.csv"
            dur = args.law_seconds
            # the chirp's times are the records' (device time, which qemu runs
            # at a few % of the host's): 0.5 N from 3 to 12 Hz over 0.5 s, below
            # the detector's human band (15 Hz), whose rumble rule takes a
            # growing forced force swing above it for a rumble; inside the
            # firmware's workspace (10 cm) also when a loaded host's OUT
            # frames come late and hold the force for longer
            extra = ["--set", "serial.decim=1", "--duration", str(dur), "--experiment", "chirp",
                     "--set", "experiment.amplitude=0.5", "--set", "experiment.start_s=0.01",
                     "--set", "experiment.chirp_duration_s=0.5", "--set", "experiment.chirp_f1=3",
                     "--set", "experiment.chirp_f2=12", "--json", str(js), "--log", str(log)]
            w0 = time.monotonic()
            r = subprocess.run(law_rtd_cmd(args, proxy.path, LAW["M"], extra), capture_output=True, text=True,
                               timeout=dur * 12 + 60)
            wall = time.monotonic() - w0
            time.sleep(0.3)
            case.check(r.returncode == 0, f"mwidth-rtd exit {r.returncode}: {r.stderr.strip()[-400:]}")
            res = json.loads(js.read_text()) if js.exists() else {}
            rows = read_log(log) if log.exists() else []
            shares = read_law_share(log) if log.exists() else {}
        proxy.close()
        with proxy.lock:
            params = [m for _, m in proxy.host_msgs[n0:] if m["type"] == "P"]
            modes = [m for _, m in proxy.host_msgs[n0:] if m["type"] == "C"]
            outs = [m for _, m in proxy.host_msgs[n0:] if m["type"] == "F"]
            tel = [m for _, m in proxy.dev_msgs if m["type"] == "T"]
        tel_set = [m for m in tel if m["decim"] == 1]
        if not case.check(len(params) == 1 and rows and tel_set, f"{len(params)} PARAM, {len(rows)} log rows, "
                          f"{len(tel_set)} records"):
            return
        p = params[0]
        case.check(p["T_us"] == T_LAW_US and p["M"] == LAW["M"] and p["n"] == LAW["n"] and p["f0"] == LAW["f0"],
                   f"PARAM {p}")
        case.check([(m["mode"], m["set_id"]) for m in modes] == [(hil.MODE_LAW, p["set_id"]), (hil.MODE_IO, 0)],
                   f"MODE messages {modes}")
        case.check(res.get("mode") == "law" and res.get("device_T_us") == T_LAW_US and
                   res.get("set_id") == p["set_id"] and res.get("set_crc") == p["set_crc"],
                   f"--json mode/device_T_us/set: {[res.get(k) for k in ('mode', 'device_T_us', 'set_id')]}")
        telem = res.get("telemetry") or {}
        # every record the device sent in the run: logged or counted lost
        ks = [m["k"] for m in tel_set]
        case.check(ks == list(range(1, len(ks) + 1)), "the device's records are not k = 1, 2, ... at the proxy")
        logged = {c: (f, cnt, fl) for c, f, cnt, fl in rows}
        first, last = rows[0][0], rows[-1][0]
        sent = last - first + 1
        case.check(first == 1, f"the daemon's first logged record is k = {first}, not the law's first")
        case.check(telem.get("records") == len(rows) and len(rows) + telem.get("lost", -1) == sent,
                   f"records: {sent} sent from k {first} to {last}, {len(rows)} logged, "
                   f"json {telem}")
        case.check(all(fl & REC_DEVICE for _, _, _, fl in rows), "a log row without MW_REC_DEVICE")
        dev_s = sent * T_LAW_US * 1e-6
        # a record every law period, 10 kHz of device time (>= the 1 kHz asked)
        dts = {b["t_us"] - a["t_us"] for a, b in zip(tel_set, tel_set[1:])}
        case.check(dts == {T_LAW_US} and sent >= 500, f"{sent} records, spacing {sorted(dts)[:5]} us")
        # the host law on the logged counts (a lost record's count from the proxy)
        by_k = {m["k"]: m for m in tel_set}
        counts = [logged[k][1] if k in logged else by_k[k]["counts"] for k in range(1, last + 1)]
        case.check(all(logged[k][1] == by_k[k]["counts"] and logged[k][0] == by_k[k]["force_un"]
                       for k in logged if k in by_k), "logged counts/forces differ from what the device sent")
        rep = subprocess.run([args.replay], input=f"{LAW['M']!r} {LAW['n']} {LAW['f0']!r} {T_LAW_US} "
                             f"{LAW['F_max']!r} {DELTA!r}\n" + "\n".join(map(str, counts)) + "\n",
                             capture_output=True, text=True, check=True)
        host = [int(x) for x in rep.stdout.split()]
        # logged force = law + the exogenous force of the OUT frame the
        # record names (TELEMETRY out_seq; 0: none), exactly; and the
        # daemon's law share (the log's F, what its detector sees) is the law
        exo_of = {o["seq"]: o["force_un"] if o["flags"] & hil.OUT_AMP_ENABLE else 0 for o in outs}
        exo_of[0] = 0
        mism, matched, on, law_nonzero, unnamed, share_bad = 0, 0, 0, 0, 0, 0
        for k in range(first, last + 1):
            if k not in logged:
                continue
            dev, _, fl = logged[k]
            h = host[k - 1]
            if not by_k.get(k, {"status": 0})["status"] & hil.AMP_ENABLED:
                mism += dev != 0
                matched += dev == 0
                continue
            on += 1
            law_nonzero += h != 0
            o = by_k[k]["out_seq"] if k in by_k else None
            if o not in exo_of:
                unnamed += 1
                continue
            ok = dev == h + exo_of[o]
            matched += ok
            mism += not ok
            share_bad += ok and shares.get(k) != -h
        case.check(unnamed == 0, f"{unnamed} records name an OUT frame the daemon did not send")
        case.check(share_bad == 0, f"{share_bad} records: the daemon's law share differs from the law")
        moved = max(counts) - min(counts)
        case.check(mism == 0, f"{mism} of {len(rows)} logged forces differ from the host law + the OUT force")
        case.check(on > len(rows) // 2 and moved > 50 and law_nonzero > on // 2,
                   f"amplifier on in {on} of {len(rows)} records, moved {moved} counts, "
                   f"{law_nonzero} nonzero law forces")
        case.facts.update(wall_s=round(wall, 2), set_id=p["set_id"], device_records=len(tel_set),
                          records_in_run=sent, logged=len(rows), lost=telem.get("lost"),
                          repeated=telem.get("repeated"), device_s=round(dev_s, 3), forces_matched=matched,
                          mismatches=mism, amp_on_records=on, law_nonzero=law_nonzero, moved_counts=moved, out_frames=len(outs))
    finally:
        q.close()
    law_rtd_decim10(args, case)


def law_rtd_decim10(args, case):
    """decim 10, the default: 1 kHz of records, every one logged or counted
    lost; the device's STATS at close (no fault, no bad packet) and the MODE
    I/O that ends the law acknowledged. (At decim 1 qemu's firmware spends its
    main loop on the 10 kHz records and answers neither in time.)"""
    q, link, ident = boot(args)
    try:
        # the bad packets before the daemon (a HELLO that qemu's pty cut at boot)
        s0 = stats(link)
        proxy = Proxy(q.fd)
        proxy.start()
        with tempfile.TemporaryDirectory() as d:
            js, log = Path(d) / "run.json", Path(d) / "log.csv"
            # 0.5 N, 2 -> 10 Hz: inside the workspace rule, and below the detector's
            # human band (15 Hz), whose rumble rule takes a growing forced force
            # oscillation above it for an instability
            extra = ["--set", "serial.decim=10", "--duration", "3", "--experiment", "chirp",
                     "--set", "experiment.amplitude=0.5", "--set", "experiment.start_s=0.02",
                     "--set", "experiment.chirp_duration_s=0.5", "--set", "experiment.chirp_f1=2",
                     "--set", "experiment.chirp_f2=10", "--json", str(js), "--log", str(log)]
            r = subprocess.run(law_rtd_cmd(args, proxy.path, LAW["M"], extra), capture_output=True, text=True,
                               timeout=120)
            time.sleep(0.3)
            res = json.loads(js.read_text()) if js.exists() else {}
            rows = read_log(log) if log.exists() else []
        proxy.close()
        case.check(r.returncode == 0, f"decim 10: mwidth-rtd exit {r.returncode}: {r.stderr.strip()[-400:]}")
        m = re.search(r"device STATS: latched faults (0x[0-9a-f]+), (\d+) periods, (\d+) bad packets", r.stderr)
        before = s0["link_errors"] if s0 else -1
        case.check(m is not None and m.group(1) == "0x0" and int(m.group(3)) == before,
                   f"decim 10: the device's STATS at close: {m and m.group(0)} ({before} bad packets before the run)")
        with proxy.lock:
            tel = [mm for _, mm in proxy.dev_msgs if mm["type"] == "T"]
            acks = [mm for _, mm in proxy.dev_msgs if mm["type"] == "A" and mm["what"] == "C"]
        telem = res.get("telemetry") or {}
        if not case.check(rows and tel, f"decim 10: {len(rows)} log rows, {len(tel)} records"):
            return
        first, last = rows[0][0], rows[-1][0]
        sent = last - first + 1
        dts = {b["t_us"] - a["t_us"] for a, b in zip(tel, tel[1:])}
        case.check(first == 1 and telem.get("records") == len(rows) and len(rows) + telem.get("lost", -1) == sent,
                   f"decim 10: {sent} records sent from {first} to {last}, {len(rows)} logged, json {telem}")
        case.check(dts == {10 * T_LAW_US}, f"decim 10: record spacing {sorted(dts)[:5]} us")
        case.check(len(acks) == 2 and acks[-1]["id"] == 0 and acks[-1]["result"] == 0,
                   f"decim 10: MODE ACKs {acks}")
        case.facts.update(decim10=dict(records_in_run=sent, logged=len(rows), lost=telem.get("lost"),
                                       device_s=round(sent * 10 * T_LAW_US * 1e-6, 3),
                                       device_stats=m and m.group(0), bad_packets_before=before))
    finally:
        q.close()


# ---- faults -------------------------------------------------------------------
def case_watchdog(args, case):
    q, link, ident = boot(args)
    try:
        case.check(ident is not None and ident["watchdog_us"] == WATCHDOG_US, f"IDENT {ident}")
        proxy = Proxy(q.fd)
        proxy.start()
        cmd = [args.rtd, "--backend", "serial", "--set", f"serial.path={proxy.path}",
               "--period-us", str(T_IO_US), "--duration", "30", "-M", "0.02", *RTD_TOL] if args.rtd else None
        if cmd:
            p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        else:  # the Python host stands in, in a child process
            p = subprocess.Popen([sys.executable, "-c",
                                  "import sys,os;sys.path.insert(0,%r);import hil,time\n"
                                  "fd=os.open(%r,os.O_RDWR|os.O_NOCTTY);hil.raw(fd);l=hil.Link(fd)\n"
                                  "n=0\nwhile True:\n"
                                  " for m in l.poll(0.02):\n"
                                  "  if m['type']=='M':\n"
                                  "   l.send(hil.out_frame(n,0,1,m['seq']));n+=1\n"
                                  % (str(Path(__file__).resolve().parent), proxy.path)])
        # wait until the output is enabled for a while
        t0 = time.monotonic()
        while time.monotonic() - t0 < 20:
            time.sleep(0.2)
            with proxy.lock:
                on = [m for _, m in proxy.dev_msgs[-50:] if m["type"] == "M" and m["status"] & hil.AMP_ENABLED]
            if len(on) >= 20:
                break
        time.sleep(1.0)
        p.send_signal(signal.SIGKILL)
        p.wait()
        t0 = time.monotonic()
        while time.monotonic() - t0 < 10:      # until the device shows the output off
            time.sleep(0.2)
            with proxy.lock:
                last = [m for _, m in proxy.dev_msgs[-5:] if m["type"] == "M"]
            if last and not last[-1]["status"] & hil.AMP_ENABLED:
                break
        time.sleep(0.2)
        proxy.close()
        st = stats(link)     # the firmware's own count: periods from the last applied OUT to the trip
        with proxy.lock:
            outs = [(w, m) for w, m in proxy.host_msgs if m["type"] == "F"]
            ins = [(w, m) for w, m in proxy.dev_msgs if m["type"] == "M"]
        if not case.check(outs and ins, "no traffic"):
            return
        # the output's last enabled stretch and the frame that ends it
        last_on = max((k for k, (_, m) in enumerate(ins) if m["status"] & hil.AMP_ENABLED), default=None)
        if not case.check(last_on is not None and last_on + 1 < len(ins),
                          "the amplifier was never enabled, or stayed enabled after the host died"):
            return
        off = ins[last_on + 1][1]
        first_on = last_on
        while first_on > 0 and ins[first_on - 1][1]["status"] & hil.AMP_ENABLED:
            first_on -= 1
        if not case.check(st is not None and st["wd_trips"] >= 1, f"STATS after the trip: {st}"):
            return
        # The latency is counted from the period that applied the last valid
        # OUT frame: the firmware counts it (STATS wd_periods), and the frames
        # show it. When that frame arrived in device time depends on qemu and
        # the host, not on the firmware: on a loaded machine it came tens of
        # ms after the frame it answers (lock-step ends after 20 ms, fw.c),
        # and a starved host may let the watchdog trip before it is killed.
        lat = st["wd_periods"] * T_IO_US
        t_applied = off["t_us"] - lat
        t_echo = next((m["t_us"] for _, m in ins if m["seq"] == outs[-1][1]["echo"]), None)
        case.facts.update(watchdog_latency_us=lat, timeout_us=WATCHDOG_US, wd_trips=st["wd_trips"],
                          enabled_s=round((off["t_us"] - ins[first_on][1]["t_us"]) * 1e-6, 3),
                          last_answer_to_off_us=None if t_echo is None else off["t_us"] - t_echo,
                          host="mwidth-rtd" if cmd else "python")
        case.check(WATCHDOG_US <= lat <= WATCHDOG_US + T_IO_US,
                   f"watchdog latency {lat} us outside [{WATCHDOG_US}, {WATCHDOG_US} + T]")
        # the frames agree: one trip; the OUT frame it counts from was applied
        # while the output was on, and answered an IN frame before that period
        case.check(st["wd_trips"] == 1, f"{st['wd_trips']} watchdog trips in one run")
        case.check(ins[first_on][1]["t_us"] <= t_applied < off["t_us"],
                   f"the last OUT frame applied at {t_applied} us, outside the output's enabled stretch")
        answered = {m["echo"] for _, m in outs}
        case.check(any(m["seq"] in answered and m["t_us"] < t_applied for _, m in ins[first_on:last_on + 1]),
                   f"no OUT frame answers an IN frame before {t_applied} us")
    finally:
        q.close()


def case_link(args, case):
    q, link, ident = boot(args)
    try:
        proxy = Proxy(q.fd)
        proxy.start()
        fd = os.open(proxy.path, os.O_RDWR | os.O_NOCTTY)
        hil.raw(fd)
        host = hil.Link(fd)
        got = []
        sent = host_io(host, 1.0, keep=got)
        # light damage, below the firmware's limit: one byte in LIGHT_FLIP
        # flipped, one in LIGHT_DROP dropped, for 3 s of host time
        i0 = len(got)
        proxy.corrupt_every, proxy.drop_every = LIGHT_FLIP, LIGHT_DROP
        sent += host_io(host, 3.0, keep=got)
        proxy.corrupt_every = proxy.drop_every = 0
        i1 = len(got)
        sent += host_io(host, 1.0, keep=got)
        s = stats(host)
        light = proxy.injected
        ins = [m for m in got if m["type"] == "M"]
        faulted = any(m["status"] & hil.FAULT for m in ins)
        phase = [m["t_us"] for m in got[i0:i1] if m["type"] == "M"]
        dev_s = (phase[-1] - phase[0]) * 1e-6 if len(phase) > 1 else 0.0
        rate = s["link_errors"] / dev_s if s and dev_s > 0 else float("inf")
        case.check(s is not None and 0 < s["link_errors"] <= light,
                   f"device counted {s and s['link_errors']} bad packets for {light} damaged bytes")
        # the damage is light only if the rate it gives is below the limit
        case.check(rate < LINK_ERR_LIMIT, f"light damage gave {rate:.0f} bad packets per device second "
                   f"(limit {LINK_ERR_LIMIT}): not light")
        case.check(not faulted, "light damage faulted the link")
        case.check(ins[-1]["status"] & hil.AMP_ENABLED, "output not enabled after resynchronising")
        case.facts.update(damaged_bytes=light, device_bad_packets=s and s["link_errors"],
                          light_device_s=round(dev_s, 3), bad_packets_per_device_s=round(rate, 1),
                          out_frames_sent=sent, out_frames_received=s and s["out_frames"])
        # every OUT frame sent is received or destroyed by a damaged byte (a
        # dropped delimiter merges two packets: at most two per byte), or
        # still on its way when STATS was asked (a few)
        case.check(s is not None and sent - 2 * light - 5 <= s["out_frames"] <= sent,
                   f"OUT frames: {sent} sent, {s and s['out_frames']} received, {light} damaged bytes")
        # heavy damage: every 10th byte flipped (every OUT frame): beyond the limit -> fault
        proxy.corrupt_every = 10
        got2 = []
        host_io(host, 2.0, keep=got2)
        proxy.corrupt_every = 0
        host_io(host, 0.5, keep=got2)
        ins2 = [m for m in got2 if m["type"] == "M"]
        case.check(ins2 and ins2[-1]["status"] & hil.FAULT and not ins2[-1]["status"] & hil.AMP_ENABLED,
                   "heavy damage did not latch the link fault with the output off")
        s2 = stats(host)
        case.facts.update(heavy_bad_packets=s2 and s2["link_errors"])
        # the host's side: bad device packets are counted by its decoder too
        case.facts.update(host_decoder_errors=host.dec.errors)
        os.close(fd)
        proxy.close()
    finally:
        q.close()


def case_link_rtd(args, case):
    """the daemon through a damaging proxy: bytes flipped both ways for part of
    a run; the daemon and the device count the bad packets, resynchronise,
    and the run completes with every frame accounted for"""
    q, link, ident = boot(args)
    try:
        proxy = Proxy(q.fd)
        proxy.start()
        with tempfile.TemporaryDirectory() as d:
            js = Path(d) / "run.json"
            cmd = [args.rtd, "--backend", "serial", "--set", f"serial.path={proxy.path}",
                   "--period-us", str(T_IO_US), "--duration", "12", "-M", "0.02",
                   "--json", str(js), *RTD_TOL]
            p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
            # the damage only while the daemon exchanges frames (its start,
            # the gate's preflight, takes seconds on a loaded host), in each
            # direction until 8 bytes were damaged (at most 6 s): on a loaded
            # host qemu's device sends few bytes, while the daemon repeats
            # its OUT frame every cycle, many per device period, so a time
            # span would put far more bad packets in a second of device time
            # than a board at 1 kHz sees at this byte error rate
            t0 = time.monotonic()
            while time.monotonic() - t0 < 30 and p.poll() is None:
                with proxy.lock:
                    if sum(m["type"] == "F" for _, m in proxy.host_msgs[-100:]) >= 20:
                        break
                time.sleep(0.1)
            time.sleep(0.5)
            proxy.corrupt_every, proxy.dev_corrupt_every = LIGHT_FLIP, LIGHT_FLIP
            t0 = time.monotonic()
            while (proxy.corrupt_every or proxy.dev_corrupt_every) and time.monotonic() - t0 < 6.0 \
                    and p.poll() is None:
                time.sleep(0.02)
                if proxy.injected >= 8:
                    proxy.corrupt_every = 0
                if proxy.dev_injected >= 8:
                    proxy.dev_corrupt_every = 0
            proxy.corrupt_every = proxy.dev_corrupt_every = 0
            case.check(p.poll() is None, "the daemon ended before the damage did (its run is too short here)")
            try:
                _, err = p.communicate(timeout=300)
            except subprocess.TimeoutExpired:
                p.kill()
                _, err = p.communicate()
            res = json.loads(js.read_text()) if js.exists() else {}
        m = re.search(r"link: (\d+) bytes, (\d+) messages, (\d+) bad packets", err)
        case.check(p.returncode == 0, f"mwidth-rtd exit {p.returncode}: {err.strip()[-300:]}")
        host_bad = int(m.group(3)) if m else 0
        # the device's own count, asked for once the daemon is gone
        fd = os.open(proxy.path, os.O_RDWR | os.O_NOCTTY)
        hil.raw(fd)
        host = hil.Link(fd)
        # (behind what the pty still holds of the daemon's frames: on a
        # loaded host qemu reads them slower than the daemon wrote them)
        s = stats(host, 30)
        os.close(fd)
        proxy.close()
        with proxy.lock:
            ins = [m for _, m in proxy.dev_msgs if m["type"] == "M"]
            outs = [m for _, m in proxy.host_msgs if m["type"] == "F"]
        n = outs[-1]["echo"] - outs[0]["echo"] + 1 if outs else 0
        answered = len({o["echo"] for o in outs})
        lost = res.get("frames_lost", -1)
        # (+1: the daemon opens the pty in the middle of the device's stream,
        # and the frame it opens in is cut)
        case.check(0 < host_bad <= proxy.dev_injected + 1,
                   f"daemon counted {host_bad} bad packets for {proxy.dev_injected} damaged device bytes")
        case.check(s is not None and 0 < s["link_errors"] <= proxy.injected,
                   f"device counted {s and s['link_errors']} bad packets for {proxy.injected} damaged host bytes")
        case.check(s is not None and not s["faults"], f"light damage latched a fault {s and s['faults']}")
        # a frame destroyed on the way is one the daemon counts as lost
        case.check(answered + lost >= n - 1 and answered + lost <= n + 1,
                   f"frames: {n} in the run, {answered} answered + {lost} lost")
        case.facts.update(frames=n, damaged_device_bytes=proxy.dev_injected, daemon_bad_packets=host_bad,
                          damaged_host_bytes=proxy.injected, device_bad_packets=s and s["link_errors"],
                          daemon_lost=lost, answered=answered)
    finally:
        q.close()


def case_param(args, case):
    q, link, ident = boot(args)
    try:
        start_law(link, 3, 10, case)
        before = []
        run_law(link, 0.3, lambda k: 0, before)
        k_before = max((m["k"] for m in before if m["type"] == "T"), default=0)
        case.check(k_before > 0, "no telemetry from set 3")
        refused = []
        for sid, kw, want in [(11, dict(M=5000.0), 2), (12, dict(bad_crc=True), 1),
                              (13, dict(T_us=1000), 3), (14, dict(n=9), 2), (15, dict(M=float("nan")), 2)]:
            p = dict(M=LAW["M"], n=LAW["n"], f0=LAW["f0"], T_us=T_LAW_US, F_max=LAW["F_max"])
            bad = kw.pop("bad_crc", False)
            p.update(kw)
            link.send(hil.param(sid, p["M"], p["n"], p["f0"], p["T_us"], p["F_max"], bad_crc=bad))
            a = link.wait(lambda m: m["type"] == "A" and m["what"] == "P" and m["id"] == sid, 5)
            case.check(a is not None and a["result"] == want, f"set {sid} {kw or 'crc'}: {a}")
            refused.append((sid, a and a["result"], a and a["detail"]))
            link.send(hil.mode(hil.MODE_LAW, sid, 10))
            a = link.wait(lambda m: m["type"] == "A" and m["what"] == "C" and m["id"] == sid, 5)
            case.check(a is not None and a["result"] != 0, f"MODE with refused set {sid} accepted")
        got = []
        run_law(link, 0.5, lambda k: 0, got)
        tel = [m for m in got if m["type"] == "T"]
        # the running set is still set 3: k continues, never restarts
        ks = [m["k"] for m in tel]
        case.check(tel and all(b > a for a, b in zip(ks, ks[1:])) and ks[0] > k_before,
                   f"telemetry shows a restarted law (k {ks[:1]} after {k_before})")
        case.facts.update(refused=refused)
    finally:
        q.close()


def case_estop(args, case):
    q, link, ident = boot(args)
    try:
        got = []
        host_io(link, 0.5, force_un=lambda k: 50000, keep=got)   # under the static friction: no motion
        link.send(hil.test(hil.TEST_ESTOP_ON))
        host_io(link, 0.5, force_un=lambda k: 50000, keep=got)
        link.send(hil.test(hil.TEST_ESTOP_OFF))
        host_io(link, 0.5, force_un=lambda k: 50000, keep=got)
        ins = [m for m in got if m["type"] == "M"]
        first = next((i for i, m in enumerate(ins) if m["status"] & hil.ESTOP), None)
        if case.check(first is not None and first > 0, "no e-stop frame"):
            case.check(ins[first - 1]["status"] & hil.AMP_ENABLED, "output was not on before the e-stop")
            case.check(all(not m["status"] & hil.AMP_ENABLED for m in ins if m["status"] & hil.ESTOP),
                       "output enabled in an e-stop period")
            case.check(ins[-1]["status"] & hil.AMP_ENABLED and not ins[-1]["status"] & hil.ESTOP,
                       "output not back after the e-stop released")
            # the virtual plant's motion: the force stopped in that period:
            # the count sequence after the e-stop is the free (friction) decay
            case.facts.update(estop_frames=sum(1 for m in ins if m["status"] & hil.ESTOP))
    finally:
        q.close()


def case_hang(args, case):
    q, link, ident = boot(args)
    try:
        got = []
        host_io(link, 0.5, keep=got)
        link.send(hil.test(hil.TEST_HANG))
        a = link.wait(lambda m: m["type"] == "A" and m["what"] == "X", 5, keep=got)
        case.check(a is not None and a["result"] == 0, f"HANG not acknowledged: {a}")
        # the MCU resets: a new IDENT arrives, unsolicited
        ident2 = link.wait(lambda m: m["type"] == "I", 10, keep=got)
        case.check(ident2 is not None and ident2["nonce"] == 0, "no reboot after the hang")
        after = []
        host_io(link, 0.5, keep=after)     # the host keeps asking for force
        ins = [m for m in after if m["type"] == "M"]
        case.check(ins and all(not m["status"] & hil.AMP_ENABLED and m["status"] & hil.FAULT for m in ins),
                   "output enabled after the watchdog reset")
        link.send(hil.mode(hil.MODE_IO))   # the host's explicit re-arm
        link.wait(lambda m: m["type"] == "A" and m["what"] == "C", 5)
        after = []
        host_io(link, 0.5, keep=after)
        ins = [m for m in after if m["type"] == "M"]
        case.check(ins and ins[-1]["status"] & hil.AMP_ENABLED, "output not back after the re-arm")
        case.facts.update(frames_after_reset_disabled=len(ins))
    finally:
        q.close()


def case_cycles(args, case):
    """guest instructions per period: -icount shift=0 makes one TIM2 tick at
    1 GHz one instruction"""
    for mode in ("io", "law"):
        q, link, ident = boot(args, ICOUNT_FAST)
        try:
            if mode == "law":
                start_law(link, 5, 10, case)
                run_law(link, 1.5, lambda k: 300000 if (k // 20) % 2 else -300000, [])
            else:
                host_io(link, 1.5, force_un=lambda k: 300000 if (k // 200) % 2 else -300000)
            s = stats(link)
            if case.check(s is not None, f"{mode}: no STATS"):
                case.facts[mode] = dict(periods=s["periods"], instructions_mean=s["cycles_mean"],
                                        instructions_max=s["cycles_max"], stack_free_bytes=s["stack_free"],
                                        tx_dropped=s["tx_dropped"])
                period_insn = (T_LAW_US if mode == "law" else T_IO_US) * 168  # at 168 MHz, ~1 IPC
                case.check(s["cycles_max"] < period_insn, f"{mode}: {s['cycles_max']} instructions > a period")
        finally:
            q.close()


CASES = {"io": case_io, "law": case_law, "watchdog": case_watchdog, "link": case_link,
         "link_rtd": case_link_rtd, "law_rtd": case_law_rtd,
         "param": case_param, "estop": case_estop, "hang": case_hang, "cycles": case_cycles}


RETRY = {"io", "watchdog", "link", "link_rtd", "law_rtd"}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--qemu", default="qemu-system-arm")
    ap.add_argument("--image", required=True)
    ap.add_argument("--replay", required=True)
    ap.add_argument("--rtd", default=None)
    ap.add_argument("--io-seconds", type=float, default=21.0)
    ap.add_argument("--law-seconds", type=float, default=6.0)
    ap.add_argument("--json", default=None)
    ap.add_argument("cases", nargs="*", default=list(CASES))
    args = ap.parse_args()
    results, failed = {}, []
    base = args
    for name in args.cases:
        args = base
        case = Case(name)
        fn = CASES[name]
        if name == "io" and not args.rtd:
            fn = case_io_python
        t0 = time.monotonic()
        for attempt in (1, 2):
            try:
                fn(args, case)
            except Exception as e:  # a crash of the harness is a failure of the case
                case.errors.append(f"{type(e).__name__}: {e}")
            # the timing cases once more on a fresh MCU: qemu is not real-time
            # (its pacing decides how many frames a damaged byte lands in, and
            # when a killed host's last frame went out); the first try's errors
            # are printed, the second decides
            if not case.errors or name not in RETRY or attempt == 2:
                break
            print(f"check-hil {name}: first try FAILED, once more: {'; '.join(case.errors)}", flush=True)
            case = Case(name)
            if name == "io":      # a slow qemu gave too little device time: twice the host time
                args = argparse.Namespace(**{**vars(args), "io_seconds": 2 * args.io_seconds})
        dt = time.monotonic() - t0
        ok = not case.errors
        results[name] = dict(ok=ok, seconds=round(dt, 1), errors=case.errors, **case.facts)
        print(f"check-hil {name}: {'ok' if ok else 'FAILED'} ({dt:.1f} s) "
              f"{json.dumps(case.facts)}{'' if ok else ' -- ' + '; '.join(case.errors)}", flush=True)
        if not ok:
            failed.append(name)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2) + "\n")
    print(f"check-hil: {len(results) - len(failed)} of {len(results)} cases passed"
          + (f"; FAILED: {' '.join(failed)}" if failed else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
