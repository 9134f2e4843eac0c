"""Benchmarks (``python -m benchmarks.NAME``); results in benchmarks/results and the README.

Importing testbed first sets one BLAS thread per process before numpy loads (``testbed/__init__.py``).
"""

import testbed  # noqa: F401
