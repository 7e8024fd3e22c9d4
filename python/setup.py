# setup.py: only to hand the cffi out-of-line API-mode build to setuptools
# (metadata lives in pyproject.toml).
from setuptools import setup

setup(cffi_modules=["mwidth/_build.py:ffi"])
