# SPDX-License-Identifier: BSD-3-Clause
"""Subcommands of the ``mwidth`` CLI, one module each (see mwidth.cli)."""
