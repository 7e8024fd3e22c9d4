# SPDX-License-Identifier: BSD-3-Clause
# docs/docs.mk: `make docs` (included by the top-level Makefile). Installs
# docs/requirements.txt (Sphinx, numpydoc, sphinx-argparse) into the project
# venv, runs the tutorial (docs/tutorial.sh: the daemon's sim backend as the
# robot, from a chirp through `mwidth design` to a safe M; its numbers and
# plots go to build/docs/gen/tutorial and it fails when a step's check does),
# builds the HTML with warnings as errors into build/docs/html, then checks with
# tests/test_docs.py that the build covers every public Python name, every
# exported C function and every CLI subcommand.

DOCS_HTML  := $(B)/docs/html
DOCS_GEN   := $(B)/docs/gen/tutorial
SPHINXOPTS ?= -W --keep-going -q

.PHONY: docs docs-tutorial

$(VENV)/.docs: $(VENV)/.deps docs/requirements.txt
	$(VPY) -m pip install -q -r docs/requirements.txt
	touch $@

# the tutorial reruns when the daemon, the package, the tutorial or the
# README (its tutorial section is checked against the run) changes
$(DOCS_GEN)/numbers.rst: docs/tutorial.sh docs/tutorial.py README.md $(RTD) $(VENV)/.pkg
	VENV=$(abspath $(VENV)) bash docs/tutorial.sh $(DOCS_GEN)

docs-tutorial: $(DOCS_GEN)/numbers.rst

docs: $(VENV)/.pkg $(VENV)/.docs $(DOCS_GEN)/numbers.rst
	$(VENV)/bin/sphinx-build -b html $(SPHINXOPTS) docs $(DOCS_HTML)
	MW_DOCS_HTML=$(abspath $(DOCS_HTML)) $(VPY) -m pytest -q tests/test_docs.py
	@echo "docs: $(DOCS_HTML)/index.html"
