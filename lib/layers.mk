# SPDX-License-Identifier: BSD-3-Clause
# lib/layers.mk: the layers of libmwidth, one folder of lib/ each, lowest
# first. A file includes only headers of its own layer and of the layers
# before it (tests/test_layers.py reads this list and checks every #include;
# a mwidth/X.h belongs to the layer of its X.c or X_*.c):
#   core      libmwidth-core.a (lib/core.mk): the force law (eq. 4), D(z)
#             (eq. 2), H(z)^n (eq. 3), the quantizer, the error codes;
#             freestanding, no heap, no stdio; internal.h lives here
#   model     what simulation and analysis share and the core does not need:
#             device presets, the filter designs, the version, error text
#   sim       the plant, the closed-loop run, the M-sweep and the monitor;
#             below analysis, so that a program linking the simulator (the
#             daemon) pulls in neither LAPACK nor threads
#   analysis  the loop model and all that needs LAPACK or threads: stability,
#             passivity, noise, the l1 norm, accuracy, renderer, gate, identify
# The Makefile, the Python build (python/mwidth/_build.py) and the gates take
# their sources from these folders; a .c file directly in lib/ is built by none.
MW_LAYERS    := core model sim analysis
MW_LAYER_SRC  = $(foreach l,$(MW_LAYERS),$(sort $(wildcard lib/$(l)/*.c)))
MW_LAYER_INC := $(patsubst %,-Ilib/%,$(MW_LAYERS))
