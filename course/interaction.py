"""Old name of :mod:`course.controllers` (mouse events -> picks and solver calls); kept for one release.

>>> import warnings
>>> with warnings.catch_warnings(record=True):
...     from course.interaction import DragController2D
>>> DragController2D.__module__
'course.controllers'
"""

import warnings

from .controllers import *  # noqa: F403
from .controllers import __all__  # noqa: F401

warnings.warn("course.interaction is now course.controllers; the old name goes in the next release",
              DeprecationWarning, stacklevel=2)
