"""The chapters' matplotlib figures (:mod:`~course.plots.plotting`).
"""
