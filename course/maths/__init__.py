"""The maths the rest is built on: homogeneous transforms (:mod:`~course.maths.transforms`), the SVD and
pseudo-inverse (:mod:`~course.maths.linalg`), and the geometry shared by picking and plotting
(:mod:`~course.maths.geometry`).
"""
