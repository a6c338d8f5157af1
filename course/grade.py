"""``python -m course.grade``: the batch grader's command (:func:`course.grading.command.main`).

The grader itself is :mod:`course.grading.grader`; this module is only the documented command's name.
"""

import sys

if __name__ == "__main__":
    # nbformat imports jsonschema, which imports the optional rfc3987_syntax if installed: it
    # compiles a grammar for 1-3 s at every start. Only the command line skips it.
    sys.modules.setdefault("rfc3987_syntax", None)
    from course.grading.command import main

    sys.exit(main())
