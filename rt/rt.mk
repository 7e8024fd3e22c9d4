# rt/rt.mk: the real-time daemon mwidth-rtd (included by the top-level Makefile).
# build/mwidth-rtd links build/libmwidth.a, libusb-1.0 and libgpiod (v2).
# `make test-rt` builds and runs the C tests of tests/rt/ (pytest runs
# tests/test_rtd*.py); `make install-rt` installs the binary, the systemd unit,
# the udev rule and the example configuration.

RT_PARSER_SRC := rt/frame.c rt/ini.c rt/config.c rt/cli.c rt/safety.c rt/hist.c
RT_CORE_SRC   := $(RT_PARSER_SRC) rt/ring.c rt/logger.c rt/rtsys.c rt/experiment.c \
                 rt/preflight.c rt/backend.c rt/backend_sim.c rt/backend_usb.c rt/gpio.c rt/rtd.c
RT_HDR        := $(wildcard rt/*.h)
RT_PKGS       := libusb-1.0 libgpiod
RT_CFLAGS     := $(shell pkg-config --cflags $(RT_PKGS) 2>/dev/null)
RT_LIBS       := $(shell pkg-config --libs $(RT_PKGS) 2>/dev/null || echo -lusb-1.0 -lgpiod) -lpthread
RT_OBJ        := $(patsubst rt/%.c,$(B)/rt/%.o,$(RT_CORE_SRC))
RTD           := $(B)/mwidth-rtd
RT_TEST_SRC   := $(sort $(wildcard tests/rt/test_*.c))
RT_TEST_BIN   := $(patsubst tests/rt/%.c,$(B)/tests/rt/%,$(RT_TEST_SRC))
UMOCKDEV_CFLAGS := $(shell pkg-config --cflags umockdev-1.0 2>/dev/null)
UMOCKDEV_LIBS   := $(shell pkg-config --libs umockdev-1.0 2>/dev/null)
SYSTEMDUNITDIR ?= $(PREFIX)/lib/systemd/system
UDEVRULESDIR   ?= $(PREFIX)/lib/udev/rules.d
RTDATADIR      ?= $(PREFIX)/share/mwidth-rtd

.PHONY: rtd test-rt install-rt uninstall-rt
all: rtd
test: test-rt
install: install-rt
uninstall: uninstall-rt

$(B)/rt/%.o: rt/%.c $(RT_HDR) $(LIB_HDR)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) $(MW_CFLAGS) $(RT_CFLAGS) -Irt -c $< -o $@

$(RTD): $(RT_OBJ) $(B)/rt/main.o $(STATIC)
	$(CC) $(CFLAGS) -o $@ $(RT_OBJ) $(B)/rt/main.o $(STATIC) $(LDFLAGS) $(RT_LIBS) $(LIB_LIBS)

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
# the USB test needs the umockdev preload library: run it under umockdev-wrapper
test-rt: $(RTD) $(RT_TEST_BIN)
	@set -e; for t in $(RT_TEST_BIN); do echo "== $$t"; \
	  case $$t in \
	  *usb|*gpio) if ! command -v umockdev-wrapper >/dev/null; then echo "SKIP $$t: umockdev-wrapper not installed"; continue; fi; \
	         rc=0; TMPDIR=$${TMPDIR:-/tmp} umockdev-wrapper $$t || rc=$$?; \
	         if [ $$rc -eq 77 ]; then echo "SKIP $$t: umockdev testbed unavailable"; elif [ $$rc -ne 0 ]; then exit $$rc; fi ;; \
	  *) $$t ;; esac; done

install-rt: $(RTD)
	install -d $(DESTDIR)$(BINDIR) $(DESTDIR)$(SYSTEMDUNITDIR) $(DESTDIR)$(UDEVRULESDIR) $(DESTDIR)$(RTDATADIR)
	install -m 755 $(RTD) $(DESTDIR)$(BINDIR)/
	sed -e 's|@BINDIR@|$(BINDIR)|' rt/mwidth-rtd.service.in > $(DESTDIR)$(SYSTEMDUNITDIR)/mwidth-rtd.service
	install -m 644 rt/60-mwidth-rtd.rules $(DESTDIR)$(UDEVRULESDIR)/
	install -m 644 rt/mwidth-rtd.ini.example $(DESTDIR)$(RTDATADIR)/

uninstall-rt:
	rm -f $(DESTDIR)$(BINDIR)/mwidth-rtd $(DESTDIR)$(SYSTEMDUNITDIR)/mwidth-rtd.service \
	      $(DESTDIR)$(UDEVRULESDIR)/60-mwidth-rtd.rules
	rm -rf $(DESTDIR)$(RTDATADIR)

# the quality gates (tests/gates.mk) build and run every tests/rt/test_*.c;
# test_rt_gpio, like the *usb* test, needs umockdev and its wrapper
$(B)/gates/san/bin/tests/rt/test_rt_gpio: SAN_CFLAGS += $(UMOCKDEV_CFLAGS) -Wno-pedantic
$(B)/gates/vg/bin/tests/rt/test_rt_gpio: CFLAGS += $(UMOCKDEV_CFLAGS) -Wno-pedantic
$(B)/gates/san/bin/tests/rt/test_rt_gpio $(B)/gates/vg/bin/tests/rt/test_rt_gpio: TEST_LIBS += $(UMOCKDEV_LIBS)
check-sanitize check-valgrind: GATE_WRAPPERS = *usb*=umockdev-wrapper;*gpio*=umockdev-wrapper

# the benchmark module runs the daemon
bench: $(RTD)
