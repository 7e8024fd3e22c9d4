#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""run_qemu.py: the host side of `make check-embedded` / `make bench-embedded`
(lib/core.mk). Standard library only.

  symbols  the core objects (host and each target) call nothing outside the
           core but the compiler's run-time helpers, memcpy/memset and, at
           init only, exp/expm1: no stdio, no heap, no LAPACK, and no libm
           reachable from any per-sample entry point (call graph from objdump)
  check    runs check.elf on each qemu machine with semihosting and requires
           every replayed quantity to be bit-identical to the host's vectors
  bench    code size (arm-none-eabi-size), stack (-fstack-usage and the
           painted-stack high-water mark), and instructions per mw_law_step
           counted in qemu's execution trace with one instruction per
           translation block (-singlestep -d exec,nochain); writes JSON
"""
from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
from pathlib import Path

CORE = ("law", "law_n", "filter_core", "lowpass", "diff", "quantize", "errors")
# entry points a control loop calls every sample
PER_SAMPLE = ("mw_law_step", "mw_law_run", "mw_lowpass_step", "mw_diff2_step",
              "mw_quantize", "mw_quantize_counts", "mw_quantize_array",
              "mw_law_status", "mw_law_saturations", "mw_law_set_M",
              "mw_law_n_step", "mw_law_n_status", "mw_law_n_set_M")
INIT_ONLY = {"exp", "expm1"}
MEM = {"memcpy", "memset", "memmove"}
# compiler run-time helpers (libgcc): ARM EABI soft-float and integer helpers
RUNTIME = re.compile(r"^(__aeabi_\w+|__(add|sub|mul|div|neg|cmp|eq|ne|lt|le|gt|ge|un|fix|float|extend|trunc)\w*[sd]f\w*)$")
TIMEOUT = 60


def objdump(tool: str, obj: str) -> dict[str, set[str]]:
    """function -> the symbols it references (branches and relocations)"""
    out = subprocess.run([tool, "-dr", "--no-show-raw-insn", obj], check=True,
                         capture_output=True, text=True).stdout
    refs: dict[str, set[str]] = {}
    cur = None
    for line in out.splitlines():
        m = re.match(r"^[0-9a-f]+ <([^>]+)>:$", line)
        if m:
            cur = m.group(1)
            refs.setdefault(cur, set())
            continue
        if cur is None:
            continue
        m = re.search(r"\sR_\w+\s+([^\s+-]+)", line)
        if m:
            sym = m.group(1)
            if sym.startswith(".text."):
                sym = sym[len(".text."):]
            refs[cur].add(sym)
            continue
        for m in re.finditer(r"<([^>+]+)(\+0x[0-9a-f]+)?>", line):
            refs[cur].add(m.group(1))
    return refs


def check_symbols(tool: str, nm: str, objs: list[str], label: str) -> list[str]:
    errors = []
    graph: dict[str, set[str]] = {}
    defined: set[str] = set()
    undefined: set[str] = set()
    for o in objs:
        graph.update(objdump(tool, o))
        for line in subprocess.run([nm, o], check=True, capture_output=True,
                                   text=True).stdout.splitlines():
            parts = line.split()
            if len(parts) == 2 and parts[0] == "U":
                undefined.add(parts[1])
            elif len(parts) == 3:
                defined.add(parts[2])
    undefined -= defined
    foreign = sorted(s for s in undefined
                     if not (RUNTIME.match(s) or s in MEM or s in INIT_ONLY))
    if foreign:
        errors.append(f"{label}: the core needs {', '.join(foreign)}")
    seen, todo = set(), [e for e in PER_SAMPLE if e in graph]
    missing = [e for e in PER_SAMPLE if e not in graph]
    if missing:
        errors.append(f"{label}: entry points not found: {', '.join(missing)}")
    while todo:
        f = todo.pop()
        if f in seen:
            continue
        seen.add(f)
        todo.extend(graph.get(f, ()))
    step, todo = set(), ["mw_law_step"] if "mw_law_step" in graph else []
    while todo:
        f = todo.pop()
        if f not in step:
            step.add(f)
            todo.extend(graph.get(f, ()))
    libm = sorted(s for s in seen if s in undefined and not (RUNTIME.match(s) or s in MEM))
    if libm:
        errors.append(f"{label}: the per-sample path calls {', '.join(libm)}")
    helpers = sorted(s for s in seen if s in undefined)
    print(f"symbols {label}: core needs only {', '.join(sorted(undefined)) or 'nothing'}; "
          f"per-sample path reaches {len(seen & graph.keys())} core functions"
          + (f" and {', '.join(helpers)}" if helpers else " and no library function")
          + f"; mw_law_step alone: {', '.join(sorted(step & undefined)) or 'no library function'}")
    return errors


def run_qemu(qemu: str, machine: str, elf: Path, extra: list[str] | None = None,
             stdout=subprocess.PIPE) -> subprocess.CompletedProcess:
    cmd = [qemu, "-M", machine, "-nographic", "-monitor", "none", "-serial", "none",
           "-semihosting-config", "enable=on,target=native", "-kernel", str(elf)]
    return subprocess.run(cmd + (extra or []), stdout=stdout, stderr=subprocess.PIPE,
                          text=True, timeout=TIMEOUT)


def parse_machines(items: list[str]) -> list[tuple[str, str]]:
    return [tuple(i.split("=", 1)) for i in items]  # type: ignore[misc]


def cmd_symbols(a) -> int:
    errors = check_symbols("objdump", "nm", a.host, "host") if a.host else []
    for cpu, *objs in a.target:
        errors += check_symbols("arm-none-eabi-objdump", "arm-none-eabi-nm", objs, cpu)
    for e in errors:
        print("check-embedded:", e)
    return 1 if errors else 0


def summary(text: str) -> dict[str, tuple[int, int, int]]:
    line = next((l for l in text.splitlines() if l.startswith("SUMMARY ")), None)
    if line is None:
        raise ValueError("no SUMMARY line")
    out = {}
    for kv in line.split()[1:]:
        k, v = kv.split("=")
        out[k] = tuple(int(x) for x in v.split("/"))
    return out


def cmd_check(a) -> int:
    bad = 0
    for cpu, machine in parse_machines(a.machine):
        p = run_qemu(a.qemu, machine, Path(a.build) / cpu / "check.elf")
        text = p.stdout + p.stderr    # qemu writes semihosting output to stderr
        try:
            s = summary(text)
        except ValueError:
            print(f"check-embedded {cpu} ({machine}): FAILED, exit {p.returncode}, no summary:\n{text[-2000:]}")
            bad += 1
            continue
        diffs = {k: v for k, v in s.items() if k != "ok" and v[0] != v[1]}
        ok = p.returncode == 0 and s["ok"] == (1,) and not diffs
        n = s["host_poles.step"][1]
        print(f"check-embedded {cpu} ({machine}): {'ok' if ok else 'FAILED'}: "
              f"{n} steps x 2 (target init, host poles), mw_law_step, mw_law_run, "
              f"status, poles and {s['quantize'][1]} quantized positions, "
              f"{s['law_n3.tau'][1]} torques of mw_law_n_step (n = 3) "
              + ("all bit-identical to the host" if not diffs else
                 "differ: " + ", ".join(f"{k} {v[0]}/{v[1]} max {v[2]} ulp" for k, v in diffs.items())))
        if not ok:
            print("\n".join(l for l in text.splitlines() if "ulp" in l))
            bad += 1
    return 1 if bad else 0


def sizes(build: Path, cpu: str) -> dict[str, dict[str, int]]:
    objs = [str(build / cpu / "lib" / "core" / f"{c}.o") for c in CORE]
    out = subprocess.run(["arm-none-eabi-size", "-d"] + objs, check=True,
                         capture_output=True, text=True).stdout.splitlines()[1:]
    res = {}
    for line in out:
        text, data, bss, *_rest, name = line.split()
        res[Path(name).stem] = {"text": int(text), "data": int(data), "bss": int(bss)}
    return res


def function_sizes(build: Path, cpu: str) -> dict[str, int]:
    """code bytes of the law's own functions (nm -S)"""
    res = {}
    for line in subprocess.run(["arm-none-eabi-nm", "-S", str(build / cpu / "lib" / "core" / "law.o")],
                               check=True, capture_output=True, text=True).stdout.splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[2] in "tT":
            res[parts[3]] = int(parts[1], 16)
    return res


def firmware_cost(build: Path, cpu: str) -> dict[str, int]:
    """flash and RAM of min.elf (init, reset, step) less null.elf (start-up only)"""
    def size(elf: str) -> tuple[int, int]:
        line = subprocess.run(["arm-none-eabi-size", "-d", str(build / cpu / elf)], check=True,
                              capture_output=True, text=True).stdout.splitlines()[1].split()
        return int(line[0]), int(line[1]) + int(line[2])
    def syms(path: Path) -> dict[str, tuple[str, int]]:
        out = {}
        for line in subprocess.run(["arm-none-eabi-nm", "-S", str(path)], check=True,
                                   capture_output=True, text=True).stdout.splitlines():
            parts = line.split()
            if len(parts) == 4:
                out[parts[3]] = (parts[2], int(parts[1], 16), parts[0])
        return out
    (ft, fr), (nt, nr) = size("min.elf"), size("null.elf")
    core = {"main", "law", "encoder_m", "force_n"}    # min_main.c's own
    for c in CORE:
        core |= set(syms(build / cpu / "lib" / "core" / f"{c}.o"))
    null = syms(build / cpu / "null.elf")
    added = {k: v for k, v in syms(build / cpu / "min.elf").items() if k not in null}
    # what the C library brings: exp/expm1 and their tables (flash), and
    # newlib's reentrancy struct behind errno (RAM)
    def total(kinds: str) -> int:    # aliases (__aeabi_dadd = __adddf3) once
        return sum({a: n for k, (t, n, a) in added.items() if k not in core and t in kinds}.values())
    lib_flash, lib_ram = total("tTrR"), total("dDbB")
    return {"flash": ft - nt, "ram": fr - nr, "flash_libs": lib_flash, "ram_libs": lib_ram}


def stack_usage(build: Path, cpu: str) -> dict[str, int]:
    res = {}
    for c in CORE:
        for line in (build / cpu / "lib" / "core" / f"{c}.su").read_text().splitlines():
            where, size, kind = line.split("\t")
            res[where.rsplit(":", 1)[-1]] = int(size)
    return res


def count_instructions(qemu: str, machine: str, elf: Path) -> tuple[list[int], int, str]:
    """instructions executed outside bench_main.c's own functions, per phase
    between calls of emb_mark(): [init 0, steps 0, init 1, steps 1, ...]"""
    own = {"main", "drive", "init_drive", "drive_n3", "init_n3", "emb_mark", "paint", "used", "emb_sp"}
    version = re.search(r"version (\d+)\.(\d+)", subprocess.run(
        [qemu, "--version"], capture_output=True, text=True).stdout)
    # one instruction per translation block: -singlestep until qemu 8.1
    newer = version is not None and (int(version.group(1)), int(version.group(2))) >= (8, 1)
    one = ["-accel", "tcg,one-insn-per-tb=on"] if newer else ["-singlestep"]
    cmd = [qemu, "-M", machine, "-nographic", "-monitor", "none", "-serial", "none",
           "-semihosting-config", "enable=on,target=native", "-kernel", str(elf),
           *one, "-d", "exec,nochain", "-D", "/dev/stdout"]
    phases: list[int] = []
    prev = None
    with subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) as p:
        assert p.stdout is not None
        for line in p.stdout:
            if not line.startswith("Trace "):
                continue
            sym = line.rsplit(None, 1)[-1]
            if sym == "emb_mark":
                if prev != "emb_mark":      # entering: a new phase starts
                    phases.append(0)
            elif phases and sym not in own:
                phases[-1] += 1
            prev = sym
        err = p.stderr.read() if p.stderr else ""
        p.wait(TIMEOUT)
    steps = int(re.search(r"STEPS (\d+)", err).group(1))
    return phases[:-1], steps, err


def cmd_bench(a) -> int:
    build = Path(a.build)
    result = {"method": "qemu-system-arm " + subprocess.run(
        [a.qemu, "--version"], capture_output=True, text=True).stdout.split("\n")[0]
        + "; instructions counted in the -singlestep -d exec,nochain trace", "machines": {}}
    for cpu, machine in parse_machines(a.machine):
        phases, steps, err = count_instructions(a.qemu, machine, build / cpu / "bench.elf")
        if len(phases) != 12:
            print(f"bench-embedded {cpu}: expected 12 phases, got {len(phases)}:\n{err}")
            return 1
        stack = {int(m.group(1)): {"init": int(m.group(2)), "step": int(m.group(3))}
                 for m in re.finditer(r"STACK n=(\d+) init=(\d+) step=(\d+)", err)}
        sz = sizes(build, cpu)
        su = stack_usage(build, cpu)
        r = {
            "machine": machine,
            "size": sz,
            "function_size": function_sizes(build, cpu),
            "firmware_cost": firmware_cost(build, cpu),
            "size_total": {k: sum(o[k] for o in sz.values()) for k in ("text", "data", "bss")},
            "stack_usage": su,
            "stack_measured": stack,
            "instructions_per_step": {n: phases[2 * n + 1] / steps for n in range(5)},
            "instructions_init": {n: phases[2 * n] for n in range(5)},
            # the n-axis law at n = m = 3 (cascade n = 2): init, then per step
            "instructions_law_n3": {"init": phases[10], "step": phases[11] / steps},
            "steps": steps,
        }
        result["machines"][cpu] = r
        ips = ", ".join(f"n={n}: {v:.1f}" for n, v in r["instructions_per_step"].items())
        fs = r["function_size"]
        print(f"bench-embedded {cpu} ({machine}): core .text {r['size_total']['text']} B "
              f"(mw_law_step {fs.get('mw_law_step')} B + law_slow {fs.get('law_slow')} B, "
              f"mw_law_run {fs.get('mw_law_run')} B), "
              f"firmware with init+reset+step: +{r['firmware_cost']['flash']} B flash "
              f"({r['firmware_cost']['flash_libs']} B of it libgcc/newlib), "
              f"+{r['firmware_cost']['ram']} B RAM ({r['firmware_cost']['ram_libs']} B of it newlib), "
              f".data {r['size_total']['data']} B, .bss {r['size_total']['bss']} B; "
              f"stack mw_law_step {su.get('mw_law_step')} B (+law_slow {su.get('law_slow')} B), "
              f"mw_law_init {su.get('mw_law_init')} B; measured high-water step "
              f"{max(s['step'] for s in stack.values())} B, init {max(s['init'] for s in stack.values())} B; "
              f"instructions/step {ips}; init {r['instructions_init'][2]} instructions (n=2); "
              f"mw_law_n_step (n = 3) {r['instructions_law_n3']['step']:.1f} instructions/step, "
              f"{r['instructions_law_n3']['step'] / (3 * r['instructions_per_step'][2]):.2f}x three n = 2 steps")
    if a.out:
        Path(a.out).write_text(json.dumps(result, indent=1) + "\n")
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--qemu", default="qemu-system-arm")
    ap.add_argument("--build", default="build/embedded")
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("symbols")
    s.add_argument("--host", nargs="+", default=[])
    s.add_argument("--target", nargs="+", action="append", default=[],
                   metavar="CPU OBJ", help="a CPU name, then its core objects")
    for name in ("check", "bench"):
        s = sub.add_parser(name)
        s.add_argument("--machine", action="append", required=True, metavar="CPU=MACHINE")
        s.add_argument("--out")
    a = ap.parse_args(argv)
    return {"symbols": cmd_symbols, "check": cmd_check, "bench": cmd_bench}[a.cmd](a)


if __name__ == "__main__":
    sys.exit(main())
