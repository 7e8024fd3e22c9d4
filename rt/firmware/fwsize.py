#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""fwsize.py: `make firmware`'s report: text/data/bss of each image
(arm-none-eabi-size) and the largest stack frames of the functions the image
links (-fstack-usage .su files, matched against the image's symbols), the
period interrupt's chain first. The stack actually used is measured at run
time (the painted stack, STATS.stack_free; make check-hil prints it)."""
import subprocess
import sys
from pathlib import Path


def main(args):
    extra = [Path(a[5:]) for a in args if a.startswith("--su=")]
    elfs = [a for a in args if not a.startswith("--su=")]
    print(subprocess.run(["arm-none-eabi-size", *elfs], check=True, capture_output=True,
                         text=True).stdout, end="")
    for elf in elfs:
        syms = {line.split()[-1].split(".")[0]
                for line in subprocess.run(["arm-none-eabi-nm", "--defined-only", elf], check=True,
                                           capture_output=True, text=True).stdout.splitlines()
                if len(line.split()) == 3 and line.split()[1] in "tT"}
        frames = []
        for su in [p for d in [Path(elf).parent, *extra] for p in d.rglob("*.su")]:
            for line in su.read_text().splitlines():
                where, size, kind = line.split("\t")
                name = where.split(":")[-1].split(".")[0]
                if name in syms:
                    frames.append((int(size), name, kind))
        frames.sort(reverse=True)
        isr = [f for f in frames if f[1] in ("fw_period_isr", "mw_law_step", "mw_plant_advance", "fw_pendsv_isr",
                                              "hw_begin", "substep", "flow", "expm_aug", "mw__expm3", "send")]
        print(f"{elf}: largest stack frames [bytes]: "
              + ", ".join(f"{n} {s}" for s, n, _ in frames[:5]))
        print(f"{elf}: period-interrupt frames [bytes]: " + ", ".join(f"{n} {s}" for s, n, _ in isr))


if __name__ == "__main__":
    main(sys.argv[1:])
