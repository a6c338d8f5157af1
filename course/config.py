"""Run-time switches read from the environment.

``COURSE_FAST=1`` (set by CI) shortens long experiments in the notebooks: fewer samples,
fewer targets. It never skips a cell.

>>> isinstance(FAST, bool)
True
"""

import os

FAST: bool = os.environ.get("COURSE_FAST", "") not in ("", "0")

#: One BLAS thread for the processes the course starts (kernels, the grader's executors, the test
#: command). The course's matrices are at most 50 x 50, too small for threads to help; on a busy
#: 2-core machine OpenBLAS's spinning threads made chapter 06 take over 150 s instead of 13 s.
ONE_BLAS_THREAD: dict[str, str] = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
                                   "NUMEXPR_NUM_THREADS": "1"}


def use_one_blas_thread(env=os.environ):
    """Set :data:`ONE_BLAS_THREAD` in ``env`` where the user has not chosen a number; returns ``env``.

    It acts on processes started afterwards (and on this one only if numpy is not imported yet).

    >>> use_one_blas_thread({"OMP_NUM_THREADS": "4"})["OMP_NUM_THREADS"]
    '4'
    >>> use_one_blas_thread({})["OPENBLAS_NUM_THREADS"]
    '1'
    """
    for var, value in ONE_BLAS_THREAD.items():
        env.setdefault(var, value)
    return env


def scaled(full: int, fast: int) -> int:
    """``fast`` when COURSE_FAST is set, else ``full``: sample counts for experiments.

    >>> scaled(1000, 100) in (1000, 100)
    True
    """
    return fast if FAST else full
