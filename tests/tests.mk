# SPDX-License-Identifier: BSD-3-Clause
# tests/tests.mk: C unit tests. Every tests/c/test_*.c is one program linked
# against the static library; `make test-c` runs them all.
TEST_C_SRC := $(sort $(wildcard tests/c/test_*.c))
TEST_C_BIN := $(patsubst tests/c/%.c,$(B)/tests/%,$(TEST_C_SRC))
TEST_LIBS  ?= $(LIB_LIBS)

$(B)/tests/%: tests/c/%.c tests/c/check.h $(STATIC)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS) $(MW_CFLAGS) -Itests/c $< -o $@ $(STATIC) $(TEST_LIBS)

.PHONY: test-c
test-c: $(TEST_C_BIN) check-abi
	@set -e; for t in $(TEST_C_BIN); do echo "== $$t"; $$t; done
