"""The front door: ``python -m course.lab`` (:mod:`~course.lab.launch`), the links between notebooks
(:mod:`~course.lab.coursemap`) and the kernel websocket with ``TCP_NODELAY`` (:mod:`~course.lab.websocket`).
"""
