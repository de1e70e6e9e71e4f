"""Experiments on Downward Lab: ``tamp compare`` and the TAMP protocol scripts.

This package is outside the planner core (``tamp/``), which knows nothing of other planners.
It needs the optional extra ``pip install '.[compare]'`` (Downward Lab, matplotlib, and the
unified-planning packagings of Fast Downward and pyperplan).
"""

EXTRA_HINT = "pip install 'tamp-planner[compare]' (in a checkout: pip install -e '.[compare]')"


class SetupError(ValueError):
    """A comparison that cannot start as asked (no such domain folder, no problems, ...)."""
