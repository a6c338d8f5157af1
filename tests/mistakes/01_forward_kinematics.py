"""Plausible wrong answers to exercises 01 (forward kinematics); see README.md."""

NOTEBOOK = "01-forward-kinematics"

MISTAKES = [
    # Question 1: the end frame of a planar arm
    {"name": "translate-then-rotate", "cell": "fk-planar-answer", "question": "fk-planar",
     "old": "T = T @ rot2(angle) @ trans2(length, 0.0)", "new": "T = T @ trans2(length, 0.0) @ rot2(angle)",
     "symptom": "translate along the link before turning it"},
    {"name": "multiply-on-the-left", "cell": "fk-planar-answer", "question": "fk-planar",
     "old": "T = T @ rot2(angle) @ trans2(length, 0.0)", "new": "T = rot2(angle) @ trans2(length, 0.0) @ T",
     "symptom": "reverse order"},
    {"name": "degrees", "cell": "fk-planar-answer", "question": "fk-planar",
     "old": "rot2(angle)", "new": "rot2(np.deg2rad(angle))",
     "symptom": "q is already in radians"},
    # Question 2: prismatic joints on tilted axes and a tool offset
    {"name": "tool-offset-forgotten", "cell": "fk-mixed-answer", "question": "fk-mixed",
     "old": "return (F @ [tip[0], tip[1], 1.0])[:2]", "new": "return F[:2, 2]",
     "symptom": "the tool offset M0 is missing"},
    {"name": "tool-offset-in-world", "cell": "fk-mixed-answer", "question": "fk-mixed",
     "old": "return (F @ [tip[0], tip[1], 1.0])[:2]", "new": "return F[:2, 2] + np.asarray(tip)",
     "symptom": "you added M0 in world coordinates"},
    {"name": "prismatic-axis-in-world", "cell": "fk-mixed-answer", "question": "fk-mixed",
     "old": "F = F @ trans2(value * data[0], value * data[1])", "new": "F = trans2(value * data[0], value * data[1]) @ F",
     "symptom": "as if the axis were in world coordinates"},
    {"name": "translate-then-rotate-with-slides", "cell": "fk-mixed-answer", "question": "fk-mixed",
     "old": "F = F @ rot2(value) @ trans2(data, 0.0)", "new": "F = F @ trans2(data, 0.0) @ rot2(value)",
     "symptom": "translate along a link before turning it"},
    # Question 3: 3D chain with mixed axes
    {"name": "rotate-about-world-axes", "cell": "fk-3d-answer", "question": "fk-3d",
     "old": "F = F @ rot3(axis, value) @ trans3(joint[2], 0.0, 0.0)",
     "new": "F = rot3(axis, value) @ F @ trans3(joint[2], 0.0, 0.0)",
     "symptom": "turn about the axes as they are in the world"},
    {"name": "slide-along-world-axis", "cell": "fk-3d-answer", "question": "fk-3d",
     "old": "F = F @ trans3(*(value * axis))", "new": "F = trans3(*(value * axis)) @ F",
     "symptom": "as if the axis were in world coordinates"},
    {"name": "translate-then-rotate-3d", "cell": "fk-3d-answer", "question": "fk-3d",
     "old": "F = F @ rot3(axis, value) @ trans3(joint[2], 0.0, 0.0)",
     "new": "F = F @ trans3(joint[2], 0.0, 0.0) @ rot3(axis, value)",
     "symptom": "translate along the link before turning it"},
    # Question 4: rank_by_motion
    {"name": "order-of-the-chain", "cell": "fk-rank-answer", "question": "fk-rank",
     "old": '    return [chain.names[k] for k in np.argsort(-moved, kind="stable")]', "new": "    return list(chain.names)",
     "symptom": "order of the joints along the arm"},
    {"name": "slide-as-a-turn", "cell": "fk-rank-answer", "question": "fk-rank",
     "old": "np.where(chain.revolute, 2 * reach * np.sin(delta / 2), delta)", "new": "2 * reach * np.sin(delta / 2)",
     "symptom": "a slide of 0.1 moves the end by exactly 0.1"},
]
