"""Plausible wrong answers to exercises 02 (analytic solutions); see README.md."""

NOTEBOOK = "02-analytic-solutions"

NONE_BRANCH = '''    if d > l1 + l2 + tol or d < abs(l1 - l2) - tol:
        return "none", []
'''
INFINITE_BRANCH = '''    if abs(l1 - l2) <= tol and d <= tol:
        return "infinite", [np.array([0.0, np.pi])]
'''

MISTAKES = [
    # Question 1: every case of the two-link arm
    {"name": "no-none-branch", "cell": "two-link-answer", "question": "two-link",
     "old": NONE_BRANCH, "new": "",
     "symptom": "it is out of reach (|M| > l1 + l2)"},
    {"name": "no-hole-in-none", "cell": "two-link-answer", "question": "two-link",
     "old": "if d > l1 + l2 + tol or d < abs(l1 - l2) - tol:", "new": "if d > l1 + l2 + tol:",
     "symptom": "inside the hole around the base"},
    {"name": "no-infinite-branch", "cell": "two-link-answer", "question": "two-link",
     "old": INFINITE_BRANCH, "new": "",
     "symptom": "every q1 reaches the base"},
    {"name": "arctan-loses-the-quadrant", "cell": "two-link-answer", "question": "two-link",
     "old": "q1 = np.arctan2(y, x) - ", "new": "q1 = np.arctan(y / x) - ",
     "symptom": "arctan(y / x) loses the quadrant"},
    {"name": "elbows-in-the-wrong-order", "cell": "two-link-answer", "question": "two-link",
     "old": "[np.arccos(c2), -np.arccos(c2)]", "new": "[-np.arccos(c2), np.arccos(c2)]",
     "symptom": "the first solution should have q2 >= 0"},
    # Question 2: three links, a given phi, the pose to move to
    {"name": "angles-compared-as-numbers", "cell": "three-link-answer", "question": "three-link",
     "old": "np.linalg.norm(wrap_angle(c - np.asarray(q_current)))", "new": "np.linalg.norm(c - np.asarray(q_current))",
     "symptom": "compared as plain numbers"},
    {"name": "limits-ignored", "cell": "three-link-answer", "question": "three-link",
     "old": "admissible = [c for c in candidates if np.all((c >= lo - 1e-9) & (c <= hi + 1e-9))]",
     "new": "admissible = candidates",
     "symptom": "is outside the limits"},
    {"name": "q3-absolute", "cell": "three-link-answer", "question": "three-link",
     "old": "np.array([a, b, phi - a - b])", "new": "np.array([a, b, phi])",
     "symptom": "q3 is relative to link 2"},
    {"name": "wrist-on-the-wrong-side", "cell": "three-link-answer", "question": "three-link",
     "old": "np.asarray(target, dtype=float) - l3 *", "new": "np.asarray(target, dtype=float) + l3 *",
     "symptom": "one link back from the target"},
    {"name": "free-joint-reset", "cell": "three-link-answer", "question": "three-link",
     "old": '''    if kind == "infinite":
        pairs = [np.array([q_current[0], np.pi])]
''', "new": "",
     "symptom": "the nearest keeps q1 where it is"},
    {"name": "always-the-first-elbow", "cell": "three-link-answer", "question": "three-link",
     "old": "min(admissible, key=lambda c: np.linalg.norm(wrap_angle(c - np.asarray(q_current))), default=None)",
     "new": "admissible[0] if admissible else None",
     "symptom": "yours is the other elbow"},
    # Question 3: reachable orientations
    {"name": "outer-circle-only", "cell": "phi-width-answer", "question": "phi-width",
     "old": "return float(2 * max(delta_far - delta_hole, 0.0))", "new": "return float(2 * delta_far)",
     "symptom": "counts only the outer circle"},
    {"name": "one-arc", "cell": "phi-width-answer", "question": "phi-width",
     "old": "return float(2 * max(delta_far - delta_hole, 0.0))", "new": "return float(max(delta_far - delta_hole, 0.0))",
     "symptom": "one of the two arcs"},
    {"name": "degrees", "cell": "phi-width-answer", "question": "phi-width",
     "old": "return float(2 * max(delta_far - delta_hole, 0.0))",
     "new": "return float(np.rad2deg(2 * max(delta_far - delta_hole, 0.0)))",
     "symptom": "in degrees"},
    # Question 4: reachable_fraction with an elbow limit
    {"name": "limits-not-passed", "cell": "elbow-limit-answer", "question": "elbow-limit",
     "old": "limits=[None, tuple(elbow_limits)]", "new": "limits=None",
     "symptom": "pass limits=[None, elbow_limits]"},
    {"name": "upper-half-plane", "cell": "elbow-limit-answer", "question": "elbow-limit",
     "old": None, "new": "def reachable_fraction(l1, l2, elbow_limits, targets):\n"
                         "    return float(np.mean(np.asarray(targets)[:, 1] >= 0))\n",
     "symptom": "the limit is on the elbow"},
    {"name": "a-limit-halves-the-workspace", "cell": "elbow-limit-answer", "question": "elbow-limit",
     "old": None, "new": "def reachable_fraction(l1, l2, elbow_limits, targets):\n    return 0.5\n",
     "symptom": "does not halve the workspace"},
]
