# SPDX-License-Identifier: BSD-3-Clause
# rt/rt.mk: the real-time daemon mwidth-rtd (included by the top-level Makefile).
# build/mwidth-rtd links build/libmwidth.a, libusb-1.0, libgpiod (v2) and
# libinih (the INI reader of rt/config.c).
# `make test-rt` builds and runs the C tests of tests/rt/ (pytest runs
# tests/test_rtd*.py); `make install-rt` installs the binary, the systemd unit,
# the udev rule and the example configuration.

RT_PARSER_SRC := rt/frame.c rt/link.c rt/config.c rt/cli.c rt/safety.c rt/hist.c
RT_CORE_SRC   := $(RT_PARSER_SRC) rt/ring.c rt/logger.c rt/rtsys.c rt/experiment.c \
                 rt/preflight.c rt/preflight_print.c rt/backend.c rt/backend_sim.c rt/backend_usb.c rt/backend_serial.c rt/gpio.c rt/journal.c rt/report.c rt/rtd.c
RT_CORE_SRC   += rt/outfile.c
RT_HDR        := $(wildcard rt/*.h)
# the configuration parser (RT_PARSER_SRC, also in the fuzz targets) needs libinih
RT_PARSER_LIBS := $(shell pkg-config --libs inih 2>/dev/null || echo -linih)
RT_PKGS       := libusb-1.0 libgpiod inih
# libsystemd (sd_notify) when present: Type=notify in the unit needs it
RT_SYSTEMD    := $(shell pkg-config --exists libsystemd 2>/dev/null && echo libsystemd)
RT_CFLAGS     := $(shell pkg-config --cflags $(RT_PKGS) $(RT_SYSTEMD) 2>/dev/null) $(if $(RT_SYSTEMD),-DMW_HAVE_SYSTEMD)
RT_LIBS       := $(shell pkg-config --libs $(RT_PKGS) $(RT_SYSTEMD) 2>/dev/null || echo -lusb-1.0 -lgpiod -linih) -lpthread
RT_OBJ        := $(patsubst rt/%.c,$(B)/rt/%.o,$(RT_CORE_SRC))
RTD           := $(B)/mwidth-rtd
# the daemon runs its preflight gate in the helper mwidth-rtd-gate (rt/preflight_child.c):
# the daemon links neither preflight.c nor LAPACK, the helper and the tests do
RTD_GATE      := $(B)/mwidth-rtd-gate
RTD_OBJ       := $(filter-out $(B)/rt/preflight.o,$(RT_OBJ)) $(B)/rt/preflight_child.o $(B)/rt/main.o
LIBEXECDIR    ?= $(PREFIX)/libexec
RT_TEST_SRC   := $(sort $(wildcard tests/rt/test_*.c))
RT_TEST_BIN   := $(patsubst tests/rt/%.c,$(B)/tests/rt/%,$(RT_TEST_SRC))
UMOCKDEV_CFLAGS := $(shell pkg-config --cflags umockdev-1.0 2>/dev/null)
UMOCKDEV_LIBS   := $(shell pkg-config --libs umockdev-1.0 2>/dev/null)
SYSTEMDUNITDIR ?= $(PREFIX)/lib/systemd/system
UDEVRULESDIR   ?= $(PREFIX)/lib/udev/rules.d
RTDATADIR      ?= $(PREFIX)/share/mwidth-rtd
SYSUSERSDIR    ?= $(PREFIX)/lib/sysusers.d
# outside PREFIX: written only by `make install-system`, never by `make install`
SYSCONFDIR     ?= /etc
LIMITSDIR      ?= $(SYSCONFDIR)/security/limits.d

.PHONY: rtd test-rt install-rt uninstall-rt install-system uninstall-system rt-config-example
all: rtd
test: test-rt
install: install-rt
uninstall: uninstall-rt

$(B)/rt/%.o: rt/%.c $(RT_HDR) $(LIB_HDR)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) $(MW_CFLAGS) $(RT_CFLAGS) -Irt -c $< -o $@

# the helper's install directory is compiled into the daemon: rebuilt when
# `make install-rt PREFIX=...` names another one (as lib/core.mk does for the .pc)
RTD_GATE_VARS := $(B)/rt/libexecdir.vars
$(RTD_GATE_VARS): rtd-gate-vars-force
	@mkdir -p $(@D)
	@echo '$(LIBEXECDIR)' | cmp -s - $@ || echo '$(LIBEXECDIR)' > $@
.PHONY: rtd-gate-vars-force
$(B)/rt/preflight_child.o: MW_CFLAGS += -DMW_RTD_LIBEXECDIR='"$(LIBEXECDIR)"'
$(B)/rt/preflight_child.o: $(RTD_GATE_VARS)

# no LAPACK in the real-time process: a libmwidth object that needs it would
# fail this link (the analysis belongs in the gate helper). Both binaries are
# linked beside and renamed over: a relink (`make install PREFIX=...` names
# another helper directory) never leaves a half-written binary to a program
# running it at that moment.
$(RTD): $(RTD_OBJ) $(STATIC) | $(RTD_GATE)
	$(CC) $(CFLAGS) -o $@.tmp $(RTD_OBJ) $(STATIC) $(LDFLAGS) $(RT_LIBS) -lm -lpthread
	mv -f $@.tmp $@

$(RTD_GATE): $(RT_OBJ) $(B)/rt/gate_main.o $(STATIC)
	$(CC) $(CFLAGS) -o $@.tmp $(RT_OBJ) $(B)/rt/gate_main.o $(STATIC) $(LDFLAGS) $(RT_LIBS) $(LIB_LIBS)
	mv -f $@.tmp $@

# the tests that build a umockdev testbed (run under umockdev-wrapper)
RT_UMOCKDEV_TESTS := test_rt_usb test_rt_gpio
# C tests: each links the daemon objects (plus umockdev where it includes it);
# test_rt_alloc wraps malloc/calloc/realloc/free to count allocations in the loop.
$(B)/tests/rt/%: tests/rt/%.c tests/c/check.h $(RT_OBJ) $(STATIC)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) $(MW_CFLAGS) $(RT_CFLAGS) -Irt -Itests/c $(if $(filter $*,$(RT_UMOCKDEV_TESTS)),$(UMOCKDEV_CFLAGS) -Wno-pedantic) \
	    $< -o $@ $(RT_OBJ) $(STATIC) $(LDFLAGS) $(if $(findstring alloc,$*),-Wl$(comma)--wrap=malloc$(comma)--wrap=calloc$(comma)--wrap=realloc$(comma)--wrap=free) \
	    $(if $(filter $*,$(RT_UMOCKDEV_TESTS)),$(UMOCKDEV_LIBS)) $(RT_LIBS) $(LIB_LIBS)
comma := ,

rtd: $(RTD)
# the LD_PRELOAD allocation counter (counts inside shared libraries too);
# test-rt preloads it before umockdev's library for the USB test (what
# umockdev-wrapper does, with the counter first, so that it sees the
# emulator's ioctl() and can set its allocations apart)
RT_ALLOC_PRELOAD := $(B)/tests/rt/libmwalloc.so
$(RT_ALLOC_PRELOAD): tests/rt/alloc_preload.c
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) -std=c99 -pedantic -Wall -Wextra $(if $(filter 1,$(MW_WERROR)),-Werror) -shared -fPIC $< -o $@ -ldl -lpthread
# the USB test needs the umockdev preload library: run it under umockdev-wrapper
# RT_TEST_RUN: the programs run (default all; `make test` leaves out the ones
# its pytest run executes with its own checks, tests/test_rtd_usb.py)
RT_TEST_RUN ?= $(RT_TEST_BIN)
test-rt: $(RTD) $(RT_TEST_BIN) $(RT_ALLOC_PRELOAD)
	@set -e; for t in $(RT_TEST_RUN); do echo "== $$t"; \
	  case $$t in \
	  *usb|*gpio) if ! command -v umockdev-wrapper >/dev/null; then echo "SKIP $$t: umockdev-wrapper not installed"; continue; fi; \
	         rc=0; case $$t in *usb) pre="$(CURDIR)/$(RT_ALLOC_PRELOAD):libumockdev-preload.so.0";; \
	                               *) pre="libumockdev-preload.so.0";; esac; \
	         TMPDIR=$${TMPDIR:-/tmp} LD_PRELOAD="$$pre$${LD_PRELOAD:+:$$LD_PRELOAD}" $$t || rc=$$?; \
	         if [ $$rc -eq 77 ]; then echo "SKIP $$t: umockdev testbed unavailable"; elif [ $$rc -ne 0 ]; then exit $$rc; fi ;; \
	  *) $$t ;; esac; done

# the example configuration and its fuzz-corpus copy are `mwidth-rtd
# --print-config` of the defaults (tests/test_rtd.py checks they are current)
RT_CONFIG_EXAMPLE := rt/mwidth-rtd.ini.example tests/fuzz/corpus/rt_config/example.ini
# the shipped example carries the licence line; the fuzz corpus copy is data, byte for byte
rt-config-example: $(RTD)
	@for f in $(RT_CONFIG_EXAMPLE); do \
	    { case $$f in rt/*) echo "; SPDX-License-Identifier: BSD-3-Clause";; esac; $(RTD) --print-config; } > $$f.tmp \
	    && mv $$f.tmp $$f && echo "wrote $$f"; done

# the man pages, generated from the parsers and kept in the tree (no Python at install)
MAN_PAGES := docs/man/mwidth.1 docs/man/mwidth-rtd.8
MANDIR    ?= $(PREFIX)/share/man
.PHONY: man
man: $(RTD) venv
	$(VPY) scripts/manpages.py --rtd $(RTD) --out docs/man

install-rt: $(RTD)
	install -d $(DESTDIR)$(BINDIR) $(DESTDIR)$(SYSTEMDUNITDIR) $(DESTDIR)$(UDEVRULESDIR) $(DESTDIR)$(RTDATADIR)
	install -m 755 $(RTD) $(DESTDIR)$(BINDIR)/
	install -d $(DESTDIR)$(LIBEXECDIR)
	install -m 755 $(RTD_GATE) $(DESTDIR)$(LIBEXECDIR)/
	sed -e 's|@BINDIR@|$(BINDIR)|' rt/mwidth-rtd.service.in > $(DESTDIR)$(SYSTEMDUNITDIR)/mwidth-rtd.service
	install -m 644 rt/60-mwidth-rtd.rules $(DESTDIR)$(UDEVRULESDIR)/
	install -d $(DESTDIR)$(SYSUSERSDIR)
	install -m 644 rt/mwidth-rtd.sysusers $(DESTDIR)$(SYSUSERSDIR)/mwidth-rtd.conf
	install -m 644 rt/mwidth-rtd.ini.example $(DESTDIR)$(RTDATADIR)/
	install -d $(DESTDIR)$(MANDIR)/man1 $(DESTDIR)$(MANDIR)/man8
	install -m 644 docs/man/mwidth.1 $(DESTDIR)$(MANDIR)/man1/
	install -m 644 docs/man/mwidth-rtd.8 $(DESTDIR)$(MANDIR)/man8/

# the host's own configuration, outside PREFIX (run as root, after `make
# install`): the real-time limits for interactive use by the group mwidth and
# the configuration the systemd unit starts with (never overwritten). Each
# file it writes is named on stdout.
install-system:
	install -d $(DESTDIR)$(LIMITSDIR)
	install -m 644 rt/95-mwidth-rtd.limits.conf $(DESTDIR)$(LIMITSDIR)/
	@echo "install-system: wrote $(DESTDIR)$(LIMITSDIR)/95-mwidth-rtd.limits.conf"
	@if [ -e $(DESTDIR)$(SYSCONFDIR)/mwidth-rtd.ini ]; then \
	    echo "install-system: kept the existing $(DESTDIR)$(SYSCONFDIR)/mwidth-rtd.ini"; \
	else install -d $(DESTDIR)$(SYSCONFDIR) && install -m 644 rt/mwidth-rtd.ini.example $(DESTDIR)$(SYSCONFDIR)/mwidth-rtd.ini && \
	    echo "install-system: wrote $(DESTDIR)$(SYSCONFDIR)/mwidth-rtd.ini (the example: edit [device] and [law] first)"; fi

uninstall-system:
	rm -f $(DESTDIR)$(LIMITSDIR)/95-mwidth-rtd.limits.conf
	@echo "uninstall-system: removed $(DESTDIR)$(LIMITSDIR)/95-mwidth-rtd.limits.conf; $(SYSCONFDIR)/mwidth-rtd.ini is yours and stays"

uninstall-rt:
	rm -f $(DESTDIR)$(BINDIR)/mwidth-rtd $(DESTDIR)$(LIBEXECDIR)/mwidth-rtd-gate $(DESTDIR)$(SYSTEMDUNITDIR)/mwidth-rtd.service \
	      $(DESTDIR)$(UDEVRULESDIR)/60-mwidth-rtd.rules $(DESTDIR)$(SYSUSERSDIR)/mwidth-rtd.conf \
	      $(DESTDIR)$(MANDIR)/man1/mwidth.1 $(DESTDIR)$(MANDIR)/man8/mwidth-rtd.8
	rm -rf $(DESTDIR)$(RTDATADIR)

# the quality gates (tests/gates.mk) build and run every tests/rt/test_*.c;
# test_rt_gpio, like the *usb* test, needs umockdev and its wrapper
$(B)/gates/san/bin/tests/rt/test_rt_gpio: SAN_CFLAGS += $(UMOCKDEV_CFLAGS) -Wno-pedantic
$(B)/gates/vg/bin/tests/rt/test_rt_gpio: CFLAGS += $(UMOCKDEV_CFLAGS) -Wno-pedantic
$(B)/gates/san/bin/tests/rt/test_rt_gpio $(B)/gates/vg/bin/tests/rt/test_rt_gpio: TEST_LIBS += $(UMOCKDEV_LIBS)
check-sanitize check-valgrind: GATE_WRAPPERS = *usb*=umockdev-wrapper;*gpio*=umockdev-wrapper

# the benchmark module runs the daemon
bench: $(RTD)
