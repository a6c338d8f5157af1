"""Run-time switches read from the environment.

``COURSE_FAST=1`` (set by CI) shortens long experiments in the notebooks: fewer samples,
fewer targets. It never skips a cell.

>>> isinstance(FAST, bool)
True
"""

import os

FAST: bool = os.environ.get("COURSE_FAST", "") not in ("", "0")


def scaled(full: int, fast: int) -> int:
    """``fast`` when COURSE_FAST is set, else ``full``: sample counts for experiments.

    >>> scaled(1000, 100) in (1000, 100)
    True
    """
    return fast if FAST else full
