# SPDX-License-Identifier: BSD-3-Clause
# tests/fuzz/fuzz.mk: libFuzzer targets. Every tests/fuzz/fuzz_<name>.c defines
# LLVMFuzzerTestOneInput and is built with clang -fsanitize=fuzzer,address,
# undefined against the library's sources (LIB_SRC) and $(RT_PARSER_SRC) (rt/rt.mk), themselves
# compiled with coverage and the same sanitizers; the parser links libinih
# ($(RT_PARSER_LIBS), uninstrumented).
#   make fuzz          each target for FUZZ_SECONDS s (default 30), one after the
#                      other, from its seed corpus tests/fuzz/corpus/<name>/ (which
#                      must exist) plus its regression inputs; new inputs go to
#                      build/fuzz/corpus/<name>/, crashes to build/fuzz/artifacts/<name>/
#   make fuzz-regress  replay every seed and regression input once (seconds)
#   make fuzz-known    replay tests/fuzz/known/<name>/: open findings that still
#                      fail (built with -DMW_FUZZ_FULL_DOMAIN, see fuzz_norm.c)
# A crash input found by `make fuzz`: fix the bug, then copy the artifact to
# tests/fuzz/regressions/<name>/ (a name saying what it was), so fuzz-regress
# and every later fuzz run replays it.
# Knobs: FUZZ_SEED (environment: a fixed libFuzzer seed, as CI uses; unset =
# random), FUZZ_SECONDS, FUZZ_TIMEOUT (s per input, default 10), FUZZ_SRC (the
# targets), FUZZ_DEFS (test-only -D flags for the targets), FUZZ_TREE (where
# corpus/, regressions/ and known/ live), FUZZ_B (build directory of the targets,
# their corpus and artifacts), FUZZ_OBJ_B (of the library objects).

FUZZ_CC      ?= clang
FUZZ_SECONDS ?= 30
FUZZ_TIMEOUT ?= 10
FUZZ_SRC     ?= $(sort $(wildcard tests/fuzz/fuzz_*.c))
FUZZ_DEFS    ?=
FUZZ_TREE    ?= tests/fuzz
FUZZ_B       ?= $(B)/fuzz
RT_PARSER_SRC ?=
RT_PARSER_LIBS ?=
FUZZ_SAN     := -fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all
FUZZ_CFLAGS  := -g -O1 -fno-omit-frame-pointer $(FUZZ_SAN) $(MW_CFLAGS) $(if $(wildcard rt),-Irt)
# the library objects do not depend on FUZZ_DEFS (those are for the targets),
# so every build of the targets can share them
FUZZ_OBJ_B   ?= $(B)/fuzz/obj
FUZZ_OBJ      = $(patsubst %.c,$(FUZZ_OBJ_B)/%.o,$(LIB_SRC) $(RT_PARSER_SRC))
FUZZ_BIN      = $(patsubst %.c,$(FUZZ_B)/bin/%,$(notdir $(FUZZ_SRC)))
FUZZ_RUN     := tests/fuzz/run_fuzz.sh

$(FUZZ_OBJ_B)/%.o: %.c $(LIB_HDR)
	@mkdir -p $(@D)
	@$(FUZZ_CC) $(FUZZ_CFLAGS) -fsanitize=fuzzer-no-link -c $< -o $@

.SECONDARY: $(FUZZ_OBJ)

# one rule per target source, wherever it lives (the gate tests plant their own)
define FUZZ_TARGET_RULE
$(FUZZ_B)/bin/$(basename $(notdir $(1))): $(1) tests/fuzz/fuzz.h $(FUZZ_OBJ)
	@mkdir -p $$(@D)
	@$(FUZZ_CC) $(FUZZ_CFLAGS) $(FUZZ_DEFS) -Itests/fuzz -fsanitize=fuzzer $(1) $(FUZZ_OBJ) -o $$@ $(if $(RT_PARSER_SRC),$(RT_PARSER_LIBS)) $(LIB_LIBS)
endef
$(foreach s,$(FUZZ_SRC),$(eval $(call FUZZ_TARGET_RULE,$(s))))

.PHONY: fuzz fuzz-build fuzz-regress fuzz-known
fuzz-build: $(FUZZ_BIN)

fuzz: $(FUZZ_BIN)
	@$(FUZZ_RUN) fuzz $(FUZZ_B) $(FUZZ_TREE) $(FUZZ_SECONDS) $(FUZZ_TIMEOUT) $(FUZZ_BIN)

fuzz-regress: $(FUZZ_BIN)
	@$(FUZZ_RUN) regress $(FUZZ_B) $(FUZZ_TREE) 0 $(FUZZ_TIMEOUT) $(FUZZ_BIN)

fuzz-known:
	@$(MAKE) -s --no-print-directory FUZZ_B=$(B)/fuzz-full FUZZ_DEFS=-DMW_FUZZ_FULL_DOMAIN \
	    $(patsubst $(FUZZ_B)/%,$(B)/fuzz-full/%,$(FUZZ_BIN))
	@$(FUZZ_RUN) known $(B)/fuzz-full $(FUZZ_TREE) 0 $(FUZZ_TIMEOUT) \
	    $(patsubst $(FUZZ_B)/%,$(B)/fuzz-full/%,$(FUZZ_BIN))
