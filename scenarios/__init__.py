"""Scenario scripts: the thesis's studies and the experiments behind the findings (``python -m scenarios.NAME``).

Importing testbed first sets one BLAS thread per process before numpy loads (``testbed/__init__.py``).
"""

import testbed  # noqa: F401
