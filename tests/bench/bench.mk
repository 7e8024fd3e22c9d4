# SPDX-License-Identifier: BSD-3-Clause
# tests/bench/bench.mk: `make bench` runs scripts/bench.py, which imports every
# tests/bench/bench_*.py module, calls its run() and prints one markdown table
# (also written to BENCH_OUT, linked from the README, and as JSON to BENCH_JSON
# for scripts that compare runs). One BLAS thread for ours and the baselines
# alike (OPENBLAS_NUM_THREADS=1). Speed figures live only
# here, never in timed tests. Other fragments add the programs they need with
# `bench: their-target`; BENCH_ONLY=core runs one module.
BENCH_OUT  ?= tests/bench/RESULTS.md
BENCH_JSON ?= tests/bench/results.json
BENCH_ONLY ?=
BENCH_BIN  := $(B)/bench/law_timing $(B)/bench/law_n_timing $(B)/bench/watch_timing $(B)/bench/libsim_baseline.so

# the bare recurrence and the library call compiled in the same build, same flags
$(B)/bench/law_timing: tests/bench/law_timing.c tests/bench/print_json.h $(STATIC) $(LIB_HDR)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) $(MW_CFLAGS) $< -o $@ $(STATIC) $(LIB_LIBS)

# the n-axis law (law_n.h) at n = 3 against three 1-DOF steps, same build
$(B)/bench/law_n_timing: tests/bench/law_n_timing.c tests/bench/print_json.h $(STATIC) $(LIB_HDR)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) $(MW_CFLAGS) $< -o $@ $(STATIC) $(LIB_LIBS)

# the detector and the law in the same build, same flags
$(B)/bench/watch_timing: tests/bench/watch_timing.c $(STATIC) $(LIB_HDR)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) $(MW_CFLAGS) $< -o $@ $(STATIC) $(LIB_LIBS)

# the simulator's plain-C baseline (bench_sim.py loads it with ctypes): the build's CFLAGS,
# no library code
$(B)/bench/libsim_baseline.so: tests/bench/sim_baseline.c
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -std=c99 -pedantic -Wall -Wextra -fPIC -shared $< -o $@ -lm

.PHONY: bench bench-build
bench-build: $(BENCH_BIN)

bench: venv bench-build embedded
	OPENBLAS_NUM_THREADS=1 MW_BUILD_DIR=$(B) $(VPY) scripts/bench.py --out $(BENCH_OUT) --json $(BENCH_JSON) \
	    $(if $(BENCH_ONLY),--only $(BENCH_ONLY))
