"""``python -m course.grade``: the batch grader's command (:func:`course.grader.main`).

The grader itself is :mod:`course.grader`; this module is only the documented command's name.
"""

import sys

if __name__ == "__main__":
    # see course.grader: skip the optional IRI grammar that jsonschema compiles at every start
    sys.modules.setdefault("rfc3987_syntax", None)
    from course.grader import main

    sys.exit(main())
