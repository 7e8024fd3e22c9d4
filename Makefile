# libmwidth: top-level build. `make` builds the static and shared library and
# mwidth.pc; `make test` runs the C unit tests and the pytest suite; `make
# install PREFIX=... DESTDIR=...`. Fragments: tests/tests.mk (C tests, gates).

VERSION      := 0.1.0
SOVERSION    := 0
PREFIX       ?= /usr/local
DESTDIR      ?=
LIBDIR       ?= $(PREFIX)/lib
INCLUDEDIR   ?= $(PREFIX)/include
BINDIR       ?= $(PREFIX)/bin
PKGCONFIGDIR ?= $(LIBDIR)/pkgconfig

CC       ?= cc
CFLAGS   ?= -O2 -g
MW_CFLAGS := -std=c99 -pedantic -Wall -Wextra -Werror -fPIC -fvisibility=hidden \
             -D_POSIX_C_SOURCE=200809L -Ilib/include -Ilib
LAPACKE_LIBS := $(shell pkg-config --libs lapacke 2>/dev/null || echo -llapacke)
LIB_LIBS  := $(LAPACKE_LIBS) -lm
PYTHON   ?= python3
VENV     ?= .venv
VPY      := $(VENV)/bin/python

B         := build
LIB_SRC   := $(sort $(wildcard lib/*.c))
LIB_OBJ   := $(patsubst lib/%.c,$(B)/lib/%.o,$(LIB_SRC))
LIB_HDR   := $(wildcard lib/*.h lib/include/*.h lib/include/mwidth/*.h)
STATIC    := $(B)/libmwidth.a
SHARED    := $(B)/libmwidth.so.$(VERSION)
PC        := $(B)/mwidth.pc

.PHONY: all lib install uninstall clean test test-c test-py venv analyze check-abi
all: lib
lib: $(STATIC) $(SHARED) $(PC)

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

$(PC): lib/mwidth.pc.in Makefile
	@mkdir -p $(@D)
	sed -e 's|@PREFIX@|$(PREFIX)|' -e 's|@LIBDIR@|$(LIBDIR)|' \
	    -e 's|@INCLUDEDIR@|$(INCLUDEDIR)|' -e 's|@VERSION@|$(VERSION)|' \
	    -e 's|@LIBS_PRIVATE@|$(LIB_LIBS)|' $< > $@

install: lib
	install -d $(DESTDIR)$(LIBDIR) $(DESTDIR)$(INCLUDEDIR)/mwidth $(DESTDIR)$(PKGCONFIGDIR)
	install -m 644 $(STATIC) $(DESTDIR)$(LIBDIR)/
	install -m 755 $(SHARED) $(DESTDIR)$(LIBDIR)/
	ln -sf libmwidth.so.$(VERSION) $(DESTDIR)$(LIBDIR)/libmwidth.so.$(SOVERSION)
	ln -sf libmwidth.so.$(SOVERSION) $(DESTDIR)$(LIBDIR)/libmwidth.so
	install -m 644 lib/include/mwidth.h $(DESTDIR)$(INCLUDEDIR)/
	install -m 644 lib/include/mwidth/*.h $(DESTDIR)$(INCLUDEDIR)/mwidth/
	install -m 644 $(PC) $(DESTDIR)$(PKGCONFIGDIR)/

uninstall:
	rm -f $(DESTDIR)$(LIBDIR)/libmwidth.* $(DESTDIR)$(PKGCONFIGDIR)/mwidth.pc
	rm -rf $(DESTDIR)$(INCLUDEDIR)/mwidth $(DESTDIR)$(INCLUDEDIR)/mwidth.h

# only mw_ symbols may be exported
check-abi: $(SHARED)
	@bad=$$(nm -D --defined-only $(SHARED) | awk '{print $$3}' | grep -v '^mw_' || true); \
	if [ -n "$$bad" ]; then echo "check-abi: non-mw_ exports: $$bad"; exit 1; fi; \
	echo "check-abi: $$(nm -D --defined-only $(SHARED) | grep -c ' T mw_') mw_ functions exported, nothing else"

# Python harness in a virtualenv: the cffi extension compiles lib/*.c itself.
$(VENV)/.deps: python/requirements-test.txt
	$(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install -q --upgrade pip
	$(VPY) -m pip install -q -r python/requirements-test.txt
	touch $@

$(VENV)/.pkg: $(VENV)/.deps $(LIB_SRC) $(LIB_HDR) $(shell find python -name '*.py' -o -name '*.h' -o -name '*.toml' | grep -v egg-info)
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

test-py: venv lib
	$(VPY) -m pytest -q tests

clean:
	rm -rf $(B) python/build python/*.egg-info python/mwidth/_mwidth*.so
