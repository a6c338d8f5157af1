"""``python -m course.grade``: the command line of :mod:`course.grader`, the batch grader.

The module was renamed ``course.grader`` (``course.checks`` holds the checks inside the
notebooks); this name stays so that the documented command keeps working.
"""

import sys

if __name__ == "__main__":
    # see course.grader: skip the optional IRI grammar that jsonschema compiles at every start
    sys.modules.setdefault("rfc3987_syntax", None)

from .grader import *  # noqa: F403
from .grader import __all__, main  # noqa: F401

if __name__ == "__main__":
    sys.exit(main())
