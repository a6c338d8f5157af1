"""Collection rules for the whole test command.

Notebooks under tests/ are data, not chapters: the grading zoo holds deliberately broken
submissions (infinite loops, kernel deaths) and the browser fixture is served to Chromium.
nbval must not execute them.
"""

collect_ignore_glob = ["tests/grading_zoo/*", "tests/browser/*.ipynb", "_build/*"]
