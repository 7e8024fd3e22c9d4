# SPDX-License-Identifier: BSD-3-Clause
# libmwidth: top-level build. `make` builds the static and shared library and
# mwidth.pc; `make test` runs the C unit tests and the fast pytest suite,
# `make test-all` everything (`make test` + `make test-slow`, as CI does); `make install PREFIX=... DESTDIR=...`.
# Fragments: tests/tests.mk (C tests, gates).
# Packagers: CFLAGS and LDFLAGS are yours (CFLAGS defaults to -O2 -g); the
# flags the code needs are added separately; -Werror only with MW_WERROR=1 (CI).

# the one place the version lives is VERSION; version.h, mwidth.pc, the CMake
# package files and the Python package take it from there
VERSION      := $(shell cat VERSION)
# its numeric part (X.Y.Z of a development version X.Y.Z.devN): the shared
# library's file name, version.h's MAJOR/MINOR/PATCH and CMake's version
VERSION_NUM  := $(firstword $(subst .dev, ,$(VERSION)))
SOVERSION    := 1
PREFIX       ?= /usr/local
DESTDIR      ?=
LIBDIR       ?= $(PREFIX)/lib
INCLUDEDIR   ?= $(PREFIX)/include
BINDIR       ?= $(PREFIX)/bin
PKGCONFIGDIR ?= $(LIBDIR)/pkgconfig
CMAKEDIR     ?= $(LIBDIR)/cmake/mwidth

CC       ?= cc
CFLAGS   ?= -O2 -g
MW_WERROR ?= 0
# the source folders, lowest layer first (private headers in each)
include lib/layers.mk
MW_CFLAGS := -std=c99 -pedantic -Wall -Wextra -fPIC -fvisibility=hidden \
             -D_POSIX_C_SOURCE=200809L -Ilib/include $(MW_LAYER_INC)
ifeq ($(MW_WERROR),1)
MW_CFLAGS += -Werror
endif
LAPACKE_LIBS := $(shell pkg-config --libs lapacke 2>/dev/null || echo -llapacke)
LIB_LIBS  := $(LAPACKE_LIBS) -lm -lpthread
# mwidth.pc names LAPACKE as a pkg-config dependency, so that --static pulls
# in LAPACK and BLAS too; without lapacke.pc it falls back to the bare -l
PC_REQUIRES := $(if $(shell pkg-config --exists lapacke 2>/dev/null && echo y),lapacke)
PC_LIBS_PRIVATE := $(strip $(if $(PC_REQUIRES),,-llapacke) -lm -lpthread)
PYTHON   ?= python3
VENV     ?= .venv
VPY      := $(VENV)/bin/python

B         := build
LIB_SRC   := $(MW_LAYER_SRC)
LIB_OBJ   := $(patsubst lib/%.c,$(B)/lib/%.o,$(LIB_SRC))
LIB_HDR   := $(wildcard $(patsubst %,lib/%/*.h,$(MW_LAYERS)) lib/include/*.h lib/include/mwidth/*.h)
STATIC    := $(B)/libmwidth.a
SHARED    := $(B)/libmwidth.so.$(VERSION_NUM)
PC        := $(B)/mwidth.pc
CMAKE_PKG := $(B)/cmake/mwidthConfig.cmake $(B)/cmake/mwidthConfigVersion.cmake
VERSION_H := lib/include/mwidth/version.h

.PHONY: all lib install uninstall clean test test-all test-slow test-c test-py venv analyze check-abi check-abidiff check-package check-python-matrix FORCE
all: lib
lib: $(STATIC) $(SHARED) $(PC) $(CMAKE_PKG)

# version.h is generated from VERSION but kept in the tree, so that lib/ builds
# alone (the Python sdist, a controller's own build); rewritten only on change
$(VERSION_H): VERSION lib/version.h.in
	@v='$(VERSION)'; n='$(VERSION_NUM)'; maj=$${n%%.*}; rest=$${n#*.}; min=$${rest%%.*}; pat=$${rest#*.}; \
	sed -e "s|@VERSION@|$$v|" -e "s|@MAJOR@|$$maj|" -e "s|@MINOR@|$$min|" -e "s|@PATCH@|$$pat|" \
	    lib/version.h.in > $@.tmp; \
	if cmp -s $@.tmp $@; then rm -f $@.tmp; touch $@; else mv $@.tmp $@; echo "generated $@ ($$v)"; fi

$(B)/lib/%.o: lib/%.c $(LIB_HDR)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) $(MW_CFLAGS) -c $< -o $@

$(STATIC): $(LIB_OBJ)
	@rm -f $@
	ar rcs $@ $^

# relinked when the SONAME changes (the stamp holds SOVERSION among the paths)
$(SHARED): $(LIB_OBJ) $(B)/install-paths.stamp
	$(CC) -shared -Wl,-soname,libmwidth.so.$(SOVERSION) -o $@.tmp $(LIB_OBJ) $(LDFLAGS) $(LIB_LIBS)
	mv -f $@.tmp $@
	ln -sf libmwidth.so.$(VERSION_NUM) $(B)/libmwidth.so.$(SOVERSION)
	ln -sf libmwidth.so.$(SOVERSION) $(B)/libmwidth.so

# the installed paths are baked into mwidth.pc: the stamp holds them and
# changes (making mwidth.pc and the CMake files again) whenever one does
PKG_VARS := $(VERSION_NUM)|$(PREFIX)|$(LIBDIR)|$(INCLUDEDIR)|$(CMAKEDIR)|$(VERSION)|$(SOVERSION)|$(PC_REQUIRES)|$(PC_LIBS_PRIVATE)
$(B)/install-paths.stamp: FORCE
	@mkdir -p $(@D)
	@echo '$(PKG_VARS)' | cmp -s - $@ || echo '$(PKG_VARS)' > $@
FORCE:

$(PC): lib/mwidth.pc.in $(B)/install-paths.stamp
	@mkdir -p $(@D)
	sed -e 's|@PREFIX@|$(PREFIX)|' -e 's|@LIBDIR@|$(LIBDIR)|' \
	    -e 's|@INCLUDEDIR@|$(INCLUDEDIR)|' -e 's|@VERSION@|$(VERSION)|' \
	    -e 's|@REQUIRES_PRIVATE@|$(PC_REQUIRES)|' -e 's|@LIBS_PRIVATE@|$(PC_LIBS_PRIVATE)|' $< > $@

# find_package(mwidth): paths relative to the installed file itself, so a
# DESTDIR staging tree or a moved prefix works as well
$(B)/cmake/%.cmake: cmake/%.cmake.in $(B)/install-paths.stamp
	@mkdir -p $(@D)
	sed -e 's|@VERSION@|$(VERSION_NUM)|' -e 's|@SOVERSION@|$(SOVERSION)|' \
	    -e 's|@VERSION_MAJOR@|$(word 1,$(subst ., ,$(VERSION_NUM)))|' -e 's|@VERSION_MINOR@|$(word 2,$(subst ., ,$(VERSION_NUM)))|' \
	    -e "s|@SIZEOF_VOID_P@|$$(echo __SIZEOF_POINTER__ | $(CC) -E -P - | tail -n 1)|" \
	    -e "s|@LIBDIR_FROM_CMAKEDIR@|$$(realpath -m --relative-to='$(CMAKEDIR)' '$(LIBDIR)')|" \
	    -e "s|@INCLUDEDIR_FROM_CMAKEDIR@|$$(realpath -m --relative-to='$(CMAKEDIR)' '$(INCLUDEDIR)')|" $< > $@

install: lib
	install -d $(DESTDIR)$(LIBDIR) $(DESTDIR)$(INCLUDEDIR)/mwidth $(DESTDIR)$(PKGCONFIGDIR) $(DESTDIR)$(CMAKEDIR)
	install -m 644 $(STATIC) $(DESTDIR)$(LIBDIR)/
	install -m 755 $(SHARED) $(DESTDIR)$(LIBDIR)/
	ln -sf libmwidth.so.$(VERSION_NUM) $(DESTDIR)$(LIBDIR)/libmwidth.so.$(SOVERSION)
	ln -sf libmwidth.so.$(SOVERSION) $(DESTDIR)$(LIBDIR)/libmwidth.so
	install -m 644 lib/include/mwidth.h $(DESTDIR)$(INCLUDEDIR)/
	install -m 644 lib/include/mwidth/*.h $(DESTDIR)$(INCLUDEDIR)/mwidth/
	install -m 644 $(PC) $(DESTDIR)$(PKGCONFIGDIR)/
	install -m 644 $(CMAKE_PKG) $(DESTDIR)$(CMAKEDIR)/

uninstall:
	rm -f $(DESTDIR)$(LIBDIR)/libmwidth.* $(DESTDIR)$(PKGCONFIGDIR)/mwidth.pc
	rm -rf $(DESTDIR)$(INCLUDEDIR)/mwidth $(DESTDIR)$(INCLUDEDIR)/mwidth.h $(DESTDIR)$(CMAKEDIR)

# only mw_ symbols may be exported
check-abi: $(SHARED)
	@bad=$$(nm -D --defined-only $(SHARED) | awk '{print $$3}' | grep -v '^mw_' || true); \
	if [ -n "$$bad" ]; then echo "check-abi: non-mw_ exports: $$bad"; exit 1; fi; \
	echo "check-abi: $$(nm -D --defined-only $(SHARED) | grep -c ' T mw_') mw_ functions exported, nothing else"

# the ABI against the last release's (libabigail's abidiff; lib/abi/ holds the
# release's abidw description): a changed existing type needs a new SONAME
ABI_BASELINE := $(lastword $(sort $(wildcard lib/abi/libmwidth-*.abi)))
check-abidiff: $(SHARED)
	@bash scripts/check-abidiff.sh $(ABI_BASELINE) $(SHARED) lib/include $(B)/abi/abidiff.txt

# Python harness in a virtualenv: the cffi extension compiles lib/<layer>/*.c itself.
# Two layers in one .venv: the package with its plot extra (what `make
# analyze` needs: a user's environment), and the test stack on top of it
# (python/requirements-test.txt: `make venv`, which the tests and gates use).
$(VENV)/.base:
	$(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install -q --upgrade pip
	touch $@

$(VENV)/.deps: $(VENV)/.base python/requirements-test.txt
	$(VPY) -m pip install -q -r python/requirements-test.txt
	touch $@

$(VENV)/.pkg: $(VENV)/.base VERSION lib/layers.mk $(LIB_SRC) $(LIB_HDR) $(shell find python -name '*.py' -o -name '*.h' -o -name '*.toml' | grep -v egg-info)
	$(VPY) -m pip install -q "./python[plot]"
	touch $@

venv: $(VENV)/.pkg $(VENV)/.deps

# the main job on the built-in default device (the package alone, no test stack)
analyze: $(VENV)/.pkg
	$(VENV)/bin/mwidth analyze

include tests/tests.mk
# fragments owned by their parts of the tree; each may add prerequisites to
# `test`, `bench`, `install` and the quality gates
-include lib/core.mk
-include rt/rt.mk
-include rt/firmware/firmware.mk
-include tests/gates.mk
-include tests/fuzz/fuzz.mk
-include tests/bench/bench.mk
-include docs/docs.mk

# `make test`: the fast suite a contributor runs (about two minutes on two
# cores): the C tests, the daemon's C tests (test-rt of rt/rt.mk, with the
# emulated USB device's run across the 2^16 sequence wrap short) and pytest
# without the tests marked slow, on every core. `make test-slow`: what
# `make test` leaves out: the full emulated USB run and the tests marked slow
# (random sets, statistics, long runs). `make test-all` is both; CI (.ci/run)
# runs `make test`, then `make test-slow`.
# Both print the 10 slowest tests; PYTEST_ARGS adds options (e.g.
# PYTEST_ARGS=--cpu-durations=20 for the CPU time per test, tests/conftest.py).
PYTEST       := $(VPY) -m pytest -q -n auto --dist loadgroup --durations=10
PYTEST_ARGS  ?=
# what the session fixtures would build, built once before the workers start
PYTEST_BUILT := $(STATIC) $(SHARED) $(PC) $(CMAKE_PKG) $(RTD) $(RT_TEST_BIN)

test: export MW_RT_USB_SHORT := 1
# the daemon's C tests that pytest runs itself, with more checks, run once
test: RT_TEST_RUN = $(filter-out $(foreach t,loop alloc units gpio,%/test_rt_$(t)),$(RT_TEST_BIN))
test: test-c test-py
test-all: test test-slow

# in `make test` the daemon's C tests have just run (test-rt): pytest does
# not run the emulated USB device a second time
test-py: venv $(PYTEST_BUILT)
	$(if $(filter test test-all,$(MAKECMDGOALS)),MW_RT_USB_RAN=1) $(PYTEST) -m "not slow" $(PYTEST_ARGS) tests

# the full emulated USB run (the other daemon tests ran in `make test`, the same)
test-slow: venv $(PYTEST_BUILT)
	env -u MW_RT_USB_SHORT $(MAKE) --no-print-directory test-rt RT_TEST_RUN="$(filter %/test_rt_usb,$(RT_TEST_BIN))"
	MW_RT_USB_RAN=1 $(PYTEST) -m slow $(PYTEST_ARGS) tests

# the Python package as a user gets it: sdist -> wheel built from it outside
# the checkout -> auditwheel -> fresh venv -> mwidth analyze and a smoke test
check-package:
	@bash scripts/check-package.sh

# the sdist on the oldest declared Python with the oldest declared numpy, and on the newest
check-python-matrix:
	@bash scripts/check-python-matrix.sh

# everything a build writes (the venv stays: it is slow to make again)
clean:
	rm -rf $(B) python/build python/dist python/*.egg-info python/mwidth/_mwidth* \
	    python/lib mwidth-design.png out
