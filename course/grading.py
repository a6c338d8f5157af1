"""Old name of :mod:`course.checks` (the checks inside exercise notebooks); kept for one release.

>>> import warnings
>>> with warnings.catch_warnings(record=True):
...     from course.grading import Question
>>> Question.__module__
'course.checks'
"""

import warnings

from .checks import *  # noqa: F403
from .checks import __all__  # noqa: F401

warnings.warn("course.grading is now course.checks; the old name goes in the next release",
              DeprecationWarning, stacklevel=2)
