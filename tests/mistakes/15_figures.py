"""Plausible wrong answers for solutions/15-figures.ipynb (see README.md)."""

NOTEBOOK = "15-figures"

STACK_E = "    E = np.concatenate([w * np.asarray(Ek, dtype=float) for Ek, w in zip(errors, weights, strict=True)])\n"
PULL = "    return L1 + np.linalg.pinv(J2 @ N1, rcond=rcond) @ rest\n"
OWN_OFFSET = ("            if braces[-1] is not None:         # an End Site's OFFSET is the End Site's own\n"
              "                braces[-1][2] = ")

# Question 3 written line by line, each line's words split at single spaces: right for format_bvh's own layout
# (tabs only as indentation, one space between words, one statement a line), wrong for any other
BVH_BY_LINES = '''def bvh_parents(text):
    joints, braces, opening = [], [], None
    for line in text.split("\\n"):
        words = line.strip().split(" ")
        key = words[0]
        if key in ("ROOT", "JOINT"):
            opening = [words[1], braces[-1][0] if braces else None, None, 0]
            joints.append(opening)
        elif key == "End":
            opening = None
        elif key == "{":
            braces.append(opening)
        elif key == "}":
            braces.pop()
        elif key == "OFFSET" and braces[-1] is not None:
            braces[-1][2] = tuple(float(w) for w in words[1:4])
        elif key == "CHANNELS":
            braces[-1][3] = int(words[1])
        elif key == "MOTION":
            break
    return [tuple(row) for row in joints]
'''

MISTAKES = [
    # Question 1: stacked_step
    {"name": "stacked-weights-on-J-only", "cell": "stacked-answer", "question": "stacked",
     "old": STACK_E,
     "new": "    E = np.concatenate([np.asarray(Ek, dtype=float) for Ek in errors])\n",
     "symptom": "but not E's"},
    {"name": "stacked-weights-squared", "cell": "stacked-answer", "question": "stacked",
     "old": "[w * np.asarray(", "new": "[w**2 * np.asarray(",  # (both blocks, J's and E's)
     "symptom": "the weights squared"},
    {"name": "stacked-damping-not-squared", "cell": "stacked-answer", "question": "stacked",
     "old": "damping**2 * np.eye(len(E))", "new": "damping * np.eye(len(E))",
     "symptom": "the damping enters squared"},
    {"name": "stacked-damping-left-out", "cell": "stacked-answer", "question": "stacked",
     "old": "    A = J @ J.T + damping**2 * np.eye(len(E))\n    return J.T @ np.linalg.solve(A, E)\n",
     "new": "    return np.linalg.pinv(J) @ E\n", "symptom": "the damping was left out"},
    {"name": "stacked-sum-of-each-targets-step", "cell": "stacked-answer", "question": "stacked", "old": None,
     "new": "def stacked_step(jacobians, errors, weights, damping):\n"
            "    L = 0.0\n"
            "    for Jk, Ek, w in zip(jacobians, errors, weights, strict=True):\n"
            "        Jk, Ek = w * np.asarray(Jk, dtype=float), w * np.asarray(Ek, dtype=float)\n"
            "        L = L + Jk.T @ np.linalg.solve(Jk @ Jk.T + damping**2 * np.eye(len(Ek)), Ek)\n"
            "    return L\n",
     "symptom": "each target's own step"},
    # Question 2: priority_step
    {"name": "priority-no-projector", "cell": "priority-answer", "question": "priority",
     "old": PULL, "new": "    return L1 + np.linalg.pinv(J2, rcond=rcond) @ rest\n",
     "symptom": "the pull moves the pins"},
    {"name": "priority-pull-error-not-corrected", "cell": "priority-answer", "question": "priority",
     "old": "    rest = E2 - J2 @ L1 ", "new": "    rest = E2 ", "symptom": "what L1 leaves"},
    {"name": "priority-projector-sign", "cell": "priority-answer", "question": "priority",
     "old": "N1 = np.eye(J1.shape[1]) - J1_plus @ J1", "new": "N1 = J1_plus @ J1 - np.eye(J1.shape[1])",
     "symptom": "the sign of the projector"},
    {"name": "priority-projected-after-inverting", "cell": "priority-answer", "question": "priority",
     "old": PULL, "new": "    return L1 + N1 @ np.linalg.pinv(J2, rcond=rcond) @ rest\n",
     "symptom": "invert the projected Jacobian"},
    {"name": "priority-pins-not-truncated", "cell": "priority-answer", "question": "priority",
     "old": "J1_plus = np.linalg.pinv(J1, rcond=rcond)", "new": "J1_plus = np.linalg.pinv(J1)",
     "symptom": "below rcond s_0"},
    # Question 3: bvh_parents
    {"name": "bvh-end-site-as-a-joint", "cell": "bvh-answer", "question": "bvh",
     "old": 'if word in ("ROOT", "JOINT"):', "new": 'if word in ("ROOT", "JOINT", "End"):',
     "symptom": "an End Site is not a joint"},
    {"name": "bvh-parent-is-the-previous-joint", "cell": "bvh-answer", "question": "bvh",
     "old": "parent = braces[-1][0] if braces else None", "new": "parent = joints[-1][0] if joints else None",
     "symptom": "listed just before"},
    {"name": "bvh-end-site-offset-overwrites", "cell": "bvh-answer", "question": "bvh",
     "old": OWN_OFFSET, "new": "            if True:\n                joints[-1][2] = ",
     "symptom": "the OFFSET of its End Site"},
    {"name": "bvh-lines-and-single-spaces", "cell": "bvh-answer", "question": "bvh", "old": None,
     "new": BVH_BY_LINES, "symptom": "laid out otherwise"},
]
