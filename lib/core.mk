# SPDX-License-Identifier: BSD-3-Clause
# lib/core.mk: the embeddable core, libmwidth-core.a: the force law (eq. 4),
# D(z) (eq. 2), H(z)^n (eq. 3), the quantizer and the error codes. It builds
# freestanding: no LAPACK, no heap, no stdio, libm only at init (exp/expm1 for
# the filter pole); the compiler may call memcpy/memset, as GCC requires of
# any freestanding environment. libmwidth.a/.so contain the same objects.
#
#   make lib              also builds build/libmwidth-core.a and mwidth-core.pc
#   make check-embedded   host symbol check, then the core cross-compiled for
#                         Cortex-M4F (mps2-an386) and Cortex-M7 (mps2-an500),
#                         run under qemu-system-arm with semihosting against
#                         the host's test vectors (tests/embedded/)
#   make bench-embedded   code size, stack and qemu instruction counts per
#                         step -> build/embedded/bench.json (bench rows:
#                         tests/bench/bench_embedded.py)

# the core is its folder, the lowest layer (lib/layers.mk)
CORE_SRC  := $(sort $(wildcard lib/core/*.c))
CORE_OBJ  := $(patsubst lib/%.c,$(B)/lib/%.o,$(CORE_SRC))
CORE_A    := $(B)/libmwidth-core.a
CORE_PC   := $(B)/mwidth-core.pc
CORE_VARS := $(B)/mwidth-core.vars

lib: $(CORE_A) $(CORE_PC)

$(CORE_A): $(CORE_OBJ)
	@rm -f $@
	ar rcs $@ $^

# rewritten only when the install paths or the version change, so that the
# .pc follows `make install PREFIX=...`
$(CORE_VARS): core-vars-force
	@mkdir -p $(@D)
	@echo '$(PREFIX) $(LIBDIR) $(INCLUDEDIR) $(VERSION)' | cmp -s - $@ || \
	    echo '$(PREFIX) $(LIBDIR) $(INCLUDEDIR) $(VERSION)' > $@

$(CORE_PC): lib/mwidth-core.pc.in $(CORE_VARS)
	sed -e 's|@PREFIX@|$(PREFIX)|' -e 's|@LIBDIR@|$(LIBDIR)|' \
	    -e 's|@INCLUDEDIR@|$(INCLUDEDIR)|' -e 's|@VERSION@|$(VERSION)|' $< > $@

install: install-core
uninstall: uninstall-core
install-core: $(CORE_A) $(CORE_PC)
	install -d $(DESTDIR)$(LIBDIR) $(DESTDIR)$(PKGCONFIGDIR)
	install -m 644 $(CORE_A) $(DESTDIR)$(LIBDIR)/
	install -m 644 $(CORE_PC) $(DESTDIR)$(PKGCONFIGDIR)/
uninstall-core:
	rm -f $(DESTDIR)$(LIBDIR)/libmwidth-core.a $(DESTDIR)$(PKGCONFIGDIR)/mwidth-core.pc

# ---- cross build and qemu run -------------------------------------------
EMB        := $(B)/embedded
EMB_CC     ?= arm-none-eabi-gcc
EMB_QEMU   ?= qemu-system-arm
EMB_CPUS   := m4 m7
EMB_FLAGS_m4   := -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard
EMB_FLAGS_m7   := -mcpu=cortex-m7 -mthumb -mfpu=fpv5-d16 -mfloat-abi=hard
EMB_MACHINE_m4 := mps2-an386
EMB_MACHINE_m7 := mps2-an500
# -ffp-contract=off: no fused multiply-add (the M7 has VFMA.F64), as on the
# host in ISO C mode, so that the target rounds exactly as the host does
EMB_CORE_CFLAGS := -std=c99 -pedantic -Wall -Wextra -Werror -O2 -g -ffreestanding \
                   -ffp-contract=off -ffunction-sections -fdata-sections -fstack-usage \
                   -Ilib/include -Ilib/core
EMB_TEST_CFLAGS := -std=gnu99 -Wall -Wextra -Werror -O2 -g -ffreestanding -ffp-contract=off \
                   -Ilib/include -Itests/embedded -I$(EMB)
# no C library start-up or stdio: exp/expm1 from newlib's libm (which takes
# errno from its libc) and the compiler's run-time helpers
EMB_LDFLAGS := -nostdlib -T tests/embedded/mps2.ld -Wl,--gc-sections
EMB_LDLIBS  := -lm -lc -lgcc
EMB_SRC_DEP := $(wildcard tests/embedded/*.h) tests/embedded/mps2.ld

# test vectors from the host build of the same law (the core's objects, and the
# filter designs of libmwidth, which are not in the core)
$(EMB)/gen_vectors: tests/embedded/gen_vectors.c tests/embedded/vectors.h $(CORE_A) $(STATIC)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) $(MW_CFLAGS) -Itests/embedded $< -o $@ $(CORE_A) $(STATIC) $(LIB_LIBS)
$(EMB)/vectors.c: $(EMB)/gen_vectors
	$< > $@.tmp && mv $@.tmp $@

define EMB_CPU_RULES
$(EMB)/$(1)/lib/%.o: lib/%.c $(LIB_HDR)
	@mkdir -p $$(@D)
	$(EMB_CC) $(EMB_FLAGS_$(1)) $(EMB_CORE_CFLAGS) -c $$< -o $$@
$(EMB)/$(1)/libmwidth-core.a: $(patsubst lib/%.c,$(EMB)/$(1)/lib/%.o,$(CORE_SRC))
	@rm -f $$@
	arm-none-eabi-ar rcs $$@ $$^
$(EMB)/$(1)/%.elf: tests/embedded/%_main.c tests/embedded/target.c $(EMB)/vectors.c \
                   $(EMB)/$(1)/libmwidth-core.a $(EMB_SRC_DEP)
	$(EMB_CC) $(EMB_FLAGS_$(1)) $(EMB_TEST_CFLAGS) $(EMB_LDFLAGS) -Wl,-Map,$$(@:.elf=.map) \
	    -o $$@ $$< tests/embedded/target.c $(EMB)/$(1)/libmwidth-core.a $(EMB_LDLIBS)
endef
$(foreach c,$(EMB_CPUS),$(eval $(call EMB_CPU_RULES,$(c))))

EMB_ELFS := $(foreach c,$(EMB_CPUS),$(foreach p,check bench min null,$(EMB)/$(c)/$(p).elf))
EMB_RUN  := python3 tests/embedded/run_qemu.py --qemu $(EMB_QEMU) --build $(EMB)

.PHONY: core-vars-force install-core uninstall-core check-embedded bench-embedded embedded
embedded: $(EMB_ELFS)

check-embedded: $(CORE_OBJ) $(EMB_ELFS)
	$(EMB_RUN) symbols --host $(CORE_OBJ) $(foreach c,$(EMB_CPUS),--target $(c) $(patsubst lib/%.c,$(EMB)/$(c)/lib/%.o,$(CORE_SRC)))
	$(EMB_RUN) check $(foreach c,$(EMB_CPUS),--machine $(c)=$(EMB_MACHINE_$(c)))

bench-embedded: $(EMB_ELFS)
	$(EMB_RUN) bench $(foreach c,$(EMB_CPUS),--machine $(c)=$(EMB_MACHINE_$(c))) --out $(EMB)/bench.json
