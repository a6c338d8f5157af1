"""Collection rules for the whole test command.

Notebooks under tests/ are data, not chapters: the grading zoo holds deliberately broken
submissions (infinite loops, kernel deaths) and the browser fixture is served to Chromium.
nbval must not execute them.

Every process the tests start (kernels, the HTML build, the release's own test command) gets
one BLAS thread: with both cores busy, OpenBLAS's spinning threads made one chapter take
300 s instead of 5 (course.config.ONE_BLAS_THREAD).
"""

from course.config import use_one_blas_thread

use_one_blas_thread()

collect_ignore_glob = ["tests/grading_zoo/*", "tests/browser/*.ipynb", "_build/*"]
