"""Kinematic chains and how to solve them: forward kinematics and Jacobians (:mod:`~course.kinematics.chain`),
the closed forms (:mod:`~course.kinematics.analytic`) and the iterative solvers (:mod:`~course.kinematics.solvers`).
"""
