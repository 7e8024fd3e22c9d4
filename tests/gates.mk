# SPDX-License-Identifier: BSD-3-Clause
# tests/gates.mk: quality gates of libmwidth. Each target works alone and
# prints one line saying what it found (details go to $(GATE_B)/*/logs/):
#   make check-sanitize  every C test program built with ASan+UBSan, against
#                        the library sources compiled the same way
#   make check-valgrind  the same programs (normal build) under valgrind memcheck
#   make lint            cppcheck over lib/*/ and rt/ (warnings are errors, only the
#                        documented suppressions of tests/gates/cppcheck.supp),
#                        then gcc -fanalyzer over the same sources
#   make check-gates     the tests of the gates themselves (tests/test_gates.py):
#                        planted defects that each gate must catch
# The fuzz targets live in tests/fuzz/fuzz.mk (make fuzz, fuzz-regress,
# fuzz-known); the benchmark table in tests/bench/bench.mk (make bench).
#
# Knobs (also used by the gate tests to plant defects in a separate build):
#   GATE_C_SRC   C programs (default: every tests/c/test_*.c, the embedding
#                examples lib/examples/*.c, the daemon's tests/rt/test_*.c
#                (RT_TEST_SRC of rt/rt.mk), and GATE_EXTRA_C_SRC, which other
#                fragments may append to)
#   GATE_DRIVERS programs run with arguments GATE_ARGS_<name> (default: the
#                daemon mwidth-rtd on the sim backend, when rt/ exists)
#   GATE_DEFS    extra -D flags for those programs (test-only, e.g.
#                -DMW_TEST_INJECT_OOB for tests/gates/inject.c)
#   GATE_B       build directory of the gates (default build/gates)
#   LINT_SRC     files cppcheck and -fanalyzer look at; LINT_SUPP its suppressions
#   GATE_SAN_TIME_SCALE, GATE_VG_TIME_SCALE  the slowdown the deadlines of the
#                tests assume under ASan (3) and valgrind (10), MW_TEST_TIME_SCALE

GATE_B           ?= $(B)/gates
GATE_EXTRA_C_SRC ?=
GATE_BASE_C_SRC  := $(TEST_C_SRC) $(sort $(wildcard lib/examples/*.c)) $(RT_TEST_SRC)
GATE_C_SRC       ?= $(GATE_BASE_C_SRC) $(filter-out $(GATE_BASE_C_SRC),$(GATE_EXTRA_C_SRC))
GATE_DEFS        ?=
GATE_RUN         := tests/gates/run_programs.sh
# the daemon's tests (rt/rt.mk), built as rt.mk builds them: linked with its
# objects, libusb, libgpiod; the RT_UMOCKDEV_TESTS build a umockdev testbed and
# run under umockdev-wrapper (its preload library emulates the device), *alloc*
# tests wrap malloc to count allocations in the loop
RT_CORE_SRC       ?=
RT_TEST_SRC       ?=
RT_UMOCKDEV_TESTS ?= $(notdir $(basename $(filter %usb.c,$(RT_TEST_SRC))))
GATE_RT_FLAGS      = $(RT_CFLAGS) -Irt $(if $(filter $*,$(RT_UMOCKDEV_TESTS)),$(UMOCKDEV_CFLAGS) -Wno-pedantic)
GATE_RT_LINK       = $(if $(findstring alloc,$*),-Wl$(comma)--wrap=malloc$(comma)--wrap=calloc$(comma)--wrap=realloc$(comma)--wrap=free) \
                     $(if $(filter $*,$(RT_UMOCKDEV_TESTS)),$(UMOCKDEV_LIBS)) $(RT_LIBS)
empty :=
space := $(empty) $(empty)
export GATE_WRAPPERS := $(subst $(space),;,$(patsubst %,%=umockdev-wrapper,$(RT_UMOCKDEV_TESTS)))
comma := ,
# C drivers run with arguments: the daemon itself, one second on the sim
# backend with the impulse experiment and its CSV logger thread, at a 10 ms
# period and with overruns tolerated (valgrind runs it ~50x slower); the log of
# the previous gate run is replaced (--overwrite)
GATE_DRIVERS     ?= $(if $(wildcard rt/main.c),mwidth-rtd)
export GATE_ARGS_mwidth_rtd = --backend sim --duration 1 --period-us 10000 -M 0.05 \
    --experiment impulse --set daemon.overrun_fault_us=10000000 \
    --set daemon.overrun_max_consecutive=1000000 --log $(GATE_B)/mwidth-rtd.csv --overwrite

# The instrumented programs run slower: their wall-clock deadlines (an emulated
# firmware watchdog, a USB transfer timeout, a subprocess timeout) scale by
# MW_TEST_TIME_SCALE (tests/rt/timescale.h, tests/test_rtd_faults.py), which
# the tests raise further when they measure a loaded machine. Counts, cycles
# and device time never scale.
GATE_SAN_TIME_SCALE ?= 3
GATE_VG_TIME_SCALE  ?= 10
check-sanitize: export MW_TEST_TIME_SCALE = $(GATE_SAN_TIME_SCALE)
check-valgrind: export MW_TEST_TIME_SCALE = $(GATE_VG_TIME_SCALE)

# ---- check-sanitize ---------------------------------------------------------
# float-cast-overflow: gcc leaves it out of "undefined", but a double -> int
# conversion out of range is undefined behaviour in C99 (6.3.1.4).
SAN_CC     ?= $(CC)
SAN_FLAGS  := -fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all \
              -fno-omit-frame-pointer
SAN_CFLAGS := -O1 -g $(SAN_FLAGS) $(MW_CFLAGS)
SAN_LIB_OBJ = $(patsubst %.c,$(GATE_B)/san/obj/%.o,$(LIB_SRC))
SAN_RT_OBJ  = $(patsubst %.c,$(GATE_B)/san/obj/%.o,$(RT_CORE_SRC))
SAN_BIN     = $(patsubst %.c,$(GATE_B)/san/bin/%,$(GATE_C_SRC)) \
              $(patsubst %,$(GATE_B)/san/bin/%,$(GATE_DRIVERS))

$(GATE_B)/san/obj/%.o: %.c $(LIB_HDR) $(RT_HDR)
	@mkdir -p $(@D)
	@$(SAN_CC) $(SAN_CFLAGS) $(if $(filter rt/%,$<),$(RT_CFLAGS) -Irt) -c $< -o $@

.SECONDARY: $(SAN_RT_OBJ)

$(GATE_B)/san/bin/mwidth-rtd: rt/main.c $(SAN_LIB_OBJ) $(SAN_RT_OBJ)
	@mkdir -p $(@D)
	@$(SAN_CC) $(SAN_CFLAGS) $(RT_CFLAGS) -Irt $< -o $@ $(SAN_RT_OBJ) $(SAN_LIB_OBJ) $(RT_LIBS) $(LIB_LIBS)

$(GATE_B)/san/bin/tests/rt/%: tests/rt/%.c $(SAN_LIB_OBJ) $(SAN_RT_OBJ) tests/c/check.h
	@mkdir -p $(@D)
	@$(SAN_CC) $(SAN_CFLAGS) $(GATE_DEFS) $(GATE_RT_FLAGS) -Itests/c $< -o $@ $(SAN_RT_OBJ) $(SAN_LIB_OBJ) \
	    $(GATE_RT_LINK) $(TEST_LIBS)

# the objects are kept between runs (not intermediate files)
.SECONDARY: $(SAN_LIB_OBJ)

$(GATE_B)/san/bin/%: %.c $(SAN_LIB_OBJ) tests/c/check.h
	@mkdir -p $(@D)
	@$(SAN_CC) $(SAN_CFLAGS) $(GATE_DEFS) -Itests/c $< -o $@ $(SAN_LIB_OBJ) $(TEST_LIBS)

# the daemon's fault-injection table (tests/test_rtd_faults.py) and its output
# file and signal rows (tests/test_rtd_files.py) run again on
# the instrumented daemon: a sanitizer report or a valgrind error exits 99,
# which no row expects (under valgrind, the rows that need full speed are left out)
GATE_RTD_TABLE = tests/test_rtd_faults.py tests/test_rtd_files.py
GATE_TABLE_VG_SKIP = -k "not slow_growth and not sweep_stops and not stalled_pipe"
GATE_VG_WRAP = valgrind -q --error-exitcode=99 --leak-check=full --errors-for-leak-kinds=definite,indirect --show-leak-kinds=definite,indirect

.PHONY: check-sanitize
check-sanitize: $(SAN_BIN) $(if $(filter mwidth-rtd,$(GATE_DRIVERS)),venv)
	@$(if $(filter mwidth-rtd,$(GATE_DRIVERS)),MWIDTH_RTD=$(GATE_B)/san/bin/mwidth-rtd \
	    ASAN_OPTIONS=exitcode=99:detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1:exitcode=99:print_stacktrace=1 \
	    $(VPY) -m pytest -q -p no:cacheprovider -n $(or $(GATE_JOBS),2) --dist loadgroup $(GATE_RTD_TABLE) >$(GATE_B)/san/table.log 2>&1 \
	    || { tail -30 $(GATE_B)/san/table.log; echo "check-sanitize: FAILED: fault table on the sanitizer build"; exit 1; };)
	@$(GATE_RUN) sanitize $(GATE_B)/san/logs $(SAN_BIN)

# ---- check-valgrind ---------------------------------------------------------
VG_BIN = $(patsubst %.c,$(GATE_B)/vg/bin/%,$(GATE_C_SRC)) $(if $(filter mwidth-rtd,$(GATE_DRIVERS)),$(RTD))

$(GATE_B)/vg/bin/%: %.c $(STATIC) tests/c/check.h
	@mkdir -p $(@D)
	@$(CC) $(CFLAGS) $(MW_CFLAGS) $(GATE_DEFS) -Itests/c $< -o $@ $(STATIC) $(TEST_LIBS)

# the daemon's tests link its normal objects (RT_OBJ of rt/rt.mk)
$(GATE_B)/vg/bin/tests/rt/%: tests/rt/%.c $(RT_OBJ) $(STATIC) tests/c/check.h
	@mkdir -p $(@D)
	@$(CC) $(CFLAGS) $(MW_CFLAGS) $(GATE_DEFS) $(GATE_RT_FLAGS) -Itests/c $< -o $@ $(RT_OBJ) $(STATIC) \
	    $(GATE_RT_LINK) $(TEST_LIBS)

.PHONY: check-valgrind
check-valgrind: $(VG_BIN) $(if $(filter mwidth-rtd,$(GATE_DRIVERS)),venv)
	@$(if $(filter mwidth-rtd,$(GATE_DRIVERS)),mkdir -p $(GATE_B)/vg && \
	    MWIDTH_RTD=$(RTD) MWIDTH_RTD_WRAPPER='$(GATE_VG_WRAP)' $(VPY) -m pytest -q -p no:cacheprovider -n $(or $(GATE_JOBS),2) --dist loadgroup $(GATE_RTD_TABLE) $(GATE_TABLE_VG_SKIP) >$(GATE_B)/vg/table.log 2>&1 \
	    || { tail -30 $(GATE_B)/vg/table.log; echo "check-valgrind: FAILED: fault table under valgrind"; exit 1; };)
	@$(GATE_RUN) valgrind $(GATE_B)/vg/logs $(VG_BIN)

# ---- lint -------------------------------------------------------------------
# cppcheck: warning, style, performance, portability and information checks
# (the last reports suppressions that no longer match anything); any finding
# not in the suppressions file fails. Inline suppressions are not honoured (no
# --inline-suppr): every exception is in LINT_SUPP with its reason above it.
# gcc -fanalyzer (gcc 12) is kept: it is silent on lib/ and catches what
# cppcheck does not follow across calls (use after free, leaks on error paths,
# NULL dereference along a path); its findings are errors too.
LINT_SRC      ?= $(LIB_SRC) $(sort $(wildcard rt/*.c))
LINT_SUPP     ?= tests/gates/cppcheck.supp
LINT_INC      ?= -Ilib/include $(MW_LAYER_INC) $(if $(wildcard rt),-Irt)
LINT_ANALYZER ?= 1
CPPCHECK      ?= cppcheck
CPPCHECK_FLAGS := --std=c99 --language=c --enable=warning,style,performance,portability,information \
                  --error-exitcode=1 --quiet --suppressions-list=$(LINT_SUPP) \
                  --template='{file}:{line}: {severity}: {message} [{id}]' \
                  -D__GNUC__ -D_POSIX_C_SOURCE=200809L $(LINT_INC)

.PHONY: lint
lint:
	@mkdir -p $(GATE_B)/lint
	@bad=$$(awk '/^[ \t]*$$/ {why = 0; next} /^# *reason: *[^ ]/ {why = 1; next} /^#/ {next} \
	    !why {print FILENAME ":" NR ": suppression without a \"# reason:\" comment above: " $$0} \
	    {why = 0}' $(LINT_SUPP)); \
	if [ -n "$$bad" ]; then echo "$$bad"; \
	    echo "lint: FAILED: undocumented suppression(s) in $(LINT_SUPP)"; exit 1; fi
	@nsupp=$$(grep -c -v -E '^[ \t]*(#|$$)' $(LINT_SUPP)); \
	$(CPPCHECK) $(CPPCHECK_FLAGS) $(LINT_SRC) 2>$(GATE_B)/lint/cppcheck.log; rc=$$?; \
	nfind=$$(grep -c -E ': (error|warning|style|performance|portability|information): ' $(GATE_B)/lint/cppcheck.log); \
	nan=0; arc=0; \
	if [ "$(LINT_ANALYZER)" = 1 ]; then : > $(GATE_B)/lint/analyzer.log; \
	    for f in $(LINT_SRC); do \
	        $(CC) -O2 -fanalyzer $(MW_CFLAGS) -Werror $(RT_CFLAGS) $(LINT_INC) -c $$f -o /dev/null \
	            >>$(GATE_B)/lint/analyzer.log 2>&1 || arc=1; done; \
	    nan=$$(grep -c -E ': (error|warning): ' $(GATE_B)/lint/analyzer.log); fi; \
	what="cppcheck $$($(CPPCHECK) --version | sed 's/Cppcheck //') on $(words $(LINT_SRC)) files in $(sort $(dir $(LINT_SRC)))$(if $(wildcard rt),, (no rt/ yet)): $$nfind finding(s), $$nsupp documented suppression(s); gcc -fanalyzer: $(if $(filter 1,$(LINT_ANALYZER)),$$nan finding(s),off)"; \
	if [ $$rc -ne 0 ] || [ $$nfind -ne 0 ] || [ $$arc -ne 0 ] || [ $$nan -ne 0 ]; then \
	    grep -E ': (error|warning|style|performance|portability|information): ' $(GATE_B)/lint/cppcheck.log | head -40; \
	    grep -E ': (error|warning): ' $(GATE_B)/lint/analyzer.log | head -20; \
	    echo "lint: FAILED: $$what"; exit 1; fi; \
	echo "lint: OK: $$what"

# ---- tests of the gates -----------------------------------------------------
.PHONY: check-gates
check-gates: venv
	@MW_GATE_TESTS=1 $(VPY) -m pytest -q -p no:cacheprovider tests/test_gates.py

# ---- mutants of the daemon's safety paths -----------------------------------
# every comparison of rt/safety.c and of the fault paths of rt/rtd.c flipped one
# at a time (boundary and negation); the fast rt tests must kill each, or the
# mutant is listed as equivalent with its reason (tests/gates/mutate_safety.py)
.PHONY: check-mutants
check-mutants: $(STATIC)
	@$(PYTHON) tests/gates/mutate_safety.py
