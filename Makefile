# SPDX-License-Identifier: BSD-3-Clause
# libmwidth: top-level build. `make` builds the static and shared library and
# mwidth.pc; `make test` runs the C unit tests and the pytest suite; `make
# install PREFIX=... DESTDIR=...`. Fragments: tests/tests.mk (C tests, gates).
# Packagers: CFLAGS and LDFLAGS are yours (CFLAGS defaults to -O2 -g); the
# flags the code needs are added separately; -Werror only with MW_WERROR=1 (CI).

# the one place the version lives is VERSION; version.h, mwidth.pc, the CMake
# package files and the Python package take it from there
VERSION      := $(shell cat VERSION)
SOVERSION    := 0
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
SHARED    := $(B)/libmwidth.so.$(VERSION)
PC        := $(B)/mwidth.pc
CMAKE_PKG := $(B)/cmake/mwidthConfig.cmake $(B)/cmake/mwidthConfigVersion.cmake
VERSION_H := lib/include/mwidth/version.h

.PHONY: all lib install uninstall clean test test-c test-py venv analyze check-abi check-package FORCE
all: lib
lib: $(STATIC) $(SHARED) $(PC) $(CMAKE_PKG)

# version.h is generated from VERSION but kept in the tree, so that lib/ builds
# alone (the Python sdist, a controller's own build); rewritten only on change
$(VERSION_H): VERSION lib/version.h.in
	@v='$(VERSION)'; maj=$${v%%.*}; rest=$${v#*.}; min=$${rest%%.*}; pat=$${rest#*.}; \
	sed -e "s|@VERSION@|$$v|" -e "s|@MAJOR@|$$maj|" -e "s|@MINOR@|$$min|" -e "s|@PATCH@|$$pat|" \
	    lib/version.h.in > $@.tmp; \
	if cmp -s $@.tmp $@; then rm -f $@.tmp; touch $@; else mv $@.tmp $@; echo "generated $@ ($$v)"; fi

$(B)/lib/%.o: lib/%.c $(LIB_HDR)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) $(MW_CFLAGS) -c $< -o $@

$(STATIC): $(LIB_OBJ)
	@rm -f $@
	ar rcs $@ $^

$(SHARED): $(LIB_OBJ)
	$(CC) -shared -Wl,-soname,libmwidth.so.$(SOVERSION) -o $@ $^ $(LDFLAGS) $(LIB_LIBS)
	ln -sf libmwidth.so.$(VERSION) $(B)/libmwidth.so.$(SOVERSION)
	ln -sf libmwidth.so.$(SOVERSION) $(B)/libmwidth.so

# the installed paths are baked into mwidth.pc: the stamp holds them and
# changes (making mwidth.pc and the CMake files again) whenever one does
PKG_VARS := $(PREFIX)|$(LIBDIR)|$(INCLUDEDIR)|$(CMAKEDIR)|$(VERSION)|$(SOVERSION)|$(PC_REQUIRES)|$(PC_LIBS_PRIVATE)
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
	sed -e 's|@VERSION@|$(VERSION)|' -e 's|@SOVERSION@|$(SOVERSION)|' \
	    -e 's|@VERSION_MAJOR@|$(word 1,$(subst ., ,$(VERSION)))|' -e 's|@VERSION_MINOR@|$(word 2,$(subst ., ,$(VERSION)))|' \
	    -e "s|@SIZEOF_VOID_P@|$$(echo __SIZEOF_POINTER__ | $(CC) -E -P - | tail -n 1)|" \
	    -e "s|@LIBDIR_FROM_CMAKEDIR@|$$(realpath -m --relative-to='$(CMAKEDIR)' '$(LIBDIR)')|" \
	    -e "s|@INCLUDEDIR_FROM_CMAKEDIR@|$$(realpath -m --relative-to='$(CMAKEDIR)' '$(INCLUDEDIR)')|" $< > $@

install: lib
	install -d $(DESTDIR)$(LIBDIR) $(DESTDIR)$(INCLUDEDIR)/mwidth $(DESTDIR)$(PKGCONFIGDIR) $(DESTDIR)$(CMAKEDIR)
	install -m 644 $(STATIC) $(DESTDIR)$(LIBDIR)/
	install -m 755 $(SHARED) $(DESTDIR)$(LIBDIR)/
	ln -sf libmwidth.so.$(VERSION) $(DESTDIR)$(LIBDIR)/libmwidth.so.$(SOVERSION)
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

# Python harness in a virtualenv: the cffi extension compiles lib/<layer>/*.c itself.
$(VENV)/.deps: python/requirements-test.txt
	$(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install -q --upgrade pip
	$(VPY) -m pip install -q -r python/requirements-test.txt
	touch $@

$(VENV)/.pkg: $(VENV)/.deps VERSION lib/layers.mk $(LIB_SRC) $(LIB_HDR) $(shell find python -name '*.py' -o -name '*.h' -o -name '*.toml' | grep -v egg-info)
	$(VPY) -m pip install -q ./python
	touch $@

venv: $(VENV)/.pkg

# the main job on the built-in default device
analyze: venv
	$(VENV)/bin/mwidth analyze

include tests/tests.mk
# fragments owned by their parts of the tree; each may add prerequisites to
# `test`, `bench`, `install` and the quality gates
-include lib/core.mk
-include rt/rt.mk
-include tests/gates.mk
-include tests/fuzz/fuzz.mk
-include tests/bench/bench.mk
-include docs/docs.mk

test: test-c test-py

# in `make test` the daemon's C tests have just run (test-rt): pytest does not
# run the slowest, the emulated USB device's 65 600 cycles, a second time
test-py: venv lib
	$(if $(filter test,$(MAKECMDGOALS)),MW_RT_USB_RAN=1) $(VPY) -m pytest -q tests

# the Python package as a user gets it: sdist -> wheel built from it outside
# the checkout -> auditwheel -> fresh venv -> mwidth analyze and a smoke test
check-package:
	@bash scripts/check-package.sh

# everything a build writes (the venv stays: it is slow to make again)
clean:
	rm -rf $(B) python/build python/dist python/*.egg-info python/mwidth/_mwidth* \
	    python/lib mwidth-design.png out
