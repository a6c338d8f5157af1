"""The batch grader (``python -m course.grade``): the parent (:mod:`~course.grading.grader`), one trusted
:mod:`~course.grading.worker` per submission, the :mod:`~course.grading.sandbox` with its
:mod:`~course.grading.cgroups`, the sandboxed :mod:`~course.grading.executor`, the channel between them
(:mod:`~course.grading.remote`, :mod:`~course.grading.wire`), the static judgement
(:mod:`~course.grading.provenance`) and the files written (:mod:`~course.grading.results`).
"""
