"""Plausible wrong answers for solutions/14-fabrik-and-orientation.ipynb (see README.md)."""

NOTEBOOK = "14-fabrik-and-orientation"

WEIGHT = "weight_cm = weight * scale"

MISTAKES = [
    # Question 1: pose_error_and_jacobian
    {"name": "pose-error-in-the-hand-frame", "cell": "pose-answer", "question": "pose",
     "old": "M = np.asarray(R_goal, dtype=float) @ R.T", "new": "M = R.T @ np.asarray(R_goal, dtype=float)",
     "symptom": "in the hand's own frame"},
    {"name": "pose-angle-from-arcsin", "cell": "pose-answer", "question": "pose",
     "old": "angle = np.arctan2(sin, cos)", "new": "angle = np.arcsin(min(sin, 1.0))",
     "symptom": "beyond 90 degrees"},
    {"name": "pose-no-half-turn-case", "cell": "pose-answer", "question": "pose",
     "old": "    if sin > 1e-6 or cos > 0:", "new": "    if True:", "symptom": "near a half turn"},
    {"name": "pose-local-axes", "cell": "pose-answer", "question": "pose",
     "old": "F[i, :3, :3] @ np.asarray(j.axis) if j.is_revolute", "new": "np.asarray(j.axis) if j.is_revolute",
     "symptom": "in their own frames"},
    {"name": "pose-weight-missing-in-J", "cell": "pose-answer", "question": "pose",
     "old": "J = np.vstack([chain.jacobian(q), weight * axes])", "new": "J = np.vstack([chain.jacobian(q), axes])",
     "symptom": "missing from the orientation rows"},
    {"name": "pose-prismatic-turns-the-hand", "cell": "pose-answer", "question": "pose",
     "old": "if j.is_revolute else np.zeros(3)", "new": "if True else np.zeros(3)",
     "symptom": "does not turn the hand"},
    # Question 2: scaled_compromise
    {"name": "units-weight-divided", "cell": "units-answer", "question": "units",
     "old": WEIGHT, "new": "weight_cm = weight / scale", "symptom": "it does not shrink"},
    {"name": "units-weight-unchanged", "cell": "units-answer", "question": "units",
     "old": WEIGHT, "new": "weight_cm = weight", "symptom": "that many small units"},
    {"name": "units-weight-squared-scale", "cell": "units-answer", "question": "units",
     "old": WEIGHT, "new": "weight_cm = weight * scale**2", "symptom": "not a squared length"},
    {"name": "units-error-in-metres", "cell": "units-answer", "question": "units",
     "old": '"position_error_cm": float(np.linalg.norm(scale * np.asarray(goal) - arm.end_point(result.q)))',
     "new": '"position_error_cm": float(np.linalg.norm(scale * np.asarray(goal) - arm.end_point(result.q))) / scale',
     "symptom": "the error in metres"},
]

# Question 3: fabrik_link_iteration
FABRIK_HAND = '''def fabrik_link_iteration(chain, q, k, s, target):
    q = np.asarray(q, dtype=float)
    P = chain.joint_positions(q)
    old = P.copy()
    P[-1] = target
    for i in reversed(range(chain.n)):
        d = old[i] - P[i + 1]
        P[i] = P[i + 1] + chain.lengths[i] * d / np.linalg.norm(d)
    P[0] = old[0]
    for i in range(chain.n):
        d = P[i + 1] - P[i]
        P[i + 1] = P[i] + chain.lengths[i] * d / np.linalg.norm(d)
    heading = np.arctan2(P[1:, 1] - P[:-1, 1], P[1:, 0] - P[:-1, 0])
    return wrap_angle(np.diff(heading, prepend=0.0))
'''
OLD_ENDS = ("    old = np.vstack([chain.joint_positions(q)[: k + 1], chain.point_on_link(q, k, s)])  # p_0 .. p_k, c\n"
            "    reach = np.append(np.asarray(chain.lengths[:k], dtype=float), s * chain.lengths[k])  # segment lengths\n")

MISTAKES += [
    {"name": "fabrik-link-moves-the-hand", "cell": "fabrik-link-answer", "question": "fabrik-link",
     "old": None, "new": FABRIK_HAND, "symptom": "moved the hand"},
    {"name": "fabrik-link-whole-last-link", "cell": "fabrik-link-answer", "question": "fabrik-link", "old": OLD_ENDS,
     "new": "    old = chain.joint_positions(q)[: k + 2]\n"
            "    reach = np.asarray(chain.lengths[: k + 1], dtype=float)\n",
     "symptom": "has length s l_k"},
    {"name": "fabrik-link-outer-joints-zeroed", "cell": "fabrik-link-answer", "question": "fabrik-link",
     "old": "    new = q.copy()\n", "new": "    new = np.zeros_like(q)\n", "symptom": "they keep their angles"},
    {"name": "fabrik-link-link-directions", "cell": "fabrik-link-answer", "question": "fabrik-link",
     "old": "wrap_angle(np.diff(heading, prepend=0.0))", "new": "wrap_angle(heading)",
     "symptom": "change of direction from the previous link"},
    {"name": "fabrik-link-mutates-q", "cell": "fabrik-link-answer", "question": "fabrik-link",
     "old": "    new = q.copy()\n", "new": "    new = q\n", "symptom": "changed its argument q"},
]
