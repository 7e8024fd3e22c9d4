# SPDX-License-Identifier: BSD-3-Clause
"""Embedded benchmark rows: the freestanding core (lib/core.mk) on Cortex-M7
(mps2-an500, double-precision FPU fpv5-d16) next to Cortex-M4F (mps2-an386,
single-precision FPU, so doubles go through the compiler's soft-float) under
qemu-system-arm, from one run of `tests/embedded/run_qemu.py bench`:

- instructions per mw_law_step for n = 0..4, counted in qemu's execution
  trace with one instruction per translation block (-singlestep -d
  exec,nochain) over 100 steps of a 1.3 Hz + 37 Hz motion, everything the
  call executes including the soft-float helpers. Instructions, not cycles:
  qemu does not model timing (the M7 dual-issues, the M4F's soft-float
  helpers branch a lot).
- instructions per mw_law_n_step at n = m = 3 (law_n.h, cascade n = 2, a
  new Jacobian each step) next to three mw_law_step at n = 2, same trace.
- code size: .text + .rodata of the five core objects (arm-none-eabi-size),
  and what a firmware that calls mw_law_init/reset/step grows by, libgcc and
  newlib's exp/expm1 included.
- stack: the high-water mark of mw_law_step and mw_law_init over a painted
  stack, callees and run-time helpers included (-fstack-usage gives the
  frames alone; both are in the JSON).

Follows scripts/bench.py's module protocol (run() -> rows); run as a script
it prints the rows as JSON. Needs the ELFs of `make embedded`.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(os.environ.get("MW_ROOT", Path(__file__).resolve().parents[2]))
BUILD = Path(os.environ.get("MW_BUILD_DIR", ROOT / "build")) / "embedded"
BASE = "Cortex-M4F (mps2-an386), double in soft-float"


def measure() -> dict:
    out = BUILD / "bench.json"
    subprocess.run([sys.executable, str(ROOT / "tests" / "embedded" / "run_qemu.py"),
                    "--build", str(BUILD), "bench", "--machine", "m4=mps2-an386",
                    "--machine", "m7=mps2-an500", "--out", str(out)],
                   check=True, capture_output=True, text=True)
    return json.loads(out.read_text())


def run() -> list[dict]:
    d = measure()
    m4, m7 = d["machines"]["m4"], d["machines"]["m7"]
    rows = []
    for n in range(5):
        rows.append({
            "what": f"mw_law_step on Cortex-M7 (mps2-an500, fpv5-d16), n = {n}, qemu trace of 100 steps",
            "ours": m7["instructions_per_step"][str(n)], "baseline": m4["instructions_per_step"][str(n)],
            "baseline_name": BASE, "unit": "instructions/step", "goal": "",
        })
    for cpu, m in (("Cortex-M7 (mps2-an500)", m7), ("Cortex-M4F (mps2-an386)", m4)):
        rows.append({
            "what": f"mw_law_n_step, n = m = 3, on {cpu}, qemu trace of 100 steps",
            "ours": m["instructions_law_n3"]["step"], "baseline": 3 * m["instructions_per_step"]["2"],
            "baseline_name": "3 x mw_law_step (n = 2), same trace", "unit": "instructions/step",
            "goal": "<= 2x baseline",
        })
    rows.append({
        "what": "mw_law_init on Cortex-M7, n = 2 (exp/expm1 of the pole included)",
        "ours": m7["instructions_init"]["2"], "baseline": m4["instructions_init"]["2"],
        "baseline_name": BASE, "unit": "instructions", "goal": "",
    })
    rows.append({
        "what": "core code size on Cortex-M7 (law, filter_core, lowpass, diff, quantize, errors; .text + .rodata)",
        "ours": m7["size_total"]["text"], "baseline": m4["size_total"]["text"],
        "baseline_name": BASE, "unit": "bytes", "goal": "",
        "note": f".data + .bss: {m7['size_total']['data'] + m7['size_total']['bss']} B",
    })
    rows.append({
        "what": "firmware growth on Cortex-M7 for mw_law_init + reset + step (min_main.c less null_main.c)",
        "ours": m7["firmware_cost"]["flash"], "baseline": m4["firmware_cost"]["flash"],
        "baseline_name": BASE, "unit": "bytes flash", "goal": "",
        "note": f"of it libgcc/newlib (exp, expm1, tables, soft-float): M7 {m7['firmware_cost']['flash_libs']} B, "
                f"M4F {m4['firmware_cost']['flash_libs']} B; RAM +{m7['firmware_cost']['ram']} B "
                f"({m7['firmware_cost']['ram_libs']} B newlib's errno state)",
    })
    for fn in ("step", "init"):
        rows.append({
            "what": f"mw_law_{fn} stack high-water on Cortex-M7 (painted stack, callees included)",
            "ours": max(s[fn] for s in m7["stack_measured"].values()),
            "baseline": max(s[fn] for s in m4["stack_measured"].values()),
            "baseline_name": BASE, "unit": "bytes", "goal": "",
        })
    return rows


if __name__ == "__main__":
    print(json.dumps(run(), indent=1))
