"""Plausible wrong answers to exercises 03 (why inverse kinematics is hard); see README.md."""

NOTEBOOK = "03-why-ik-is-hard"

MISTAKES = [
    # Question 1: the error landscape
    {"name": "grid-transposed", "cell": "landscape-answer", "question": "landscape",
     "old": "np.asarray(q2s, dtype=float))", "new": "np.asarray(q2s, dtype=float), indexing=\"ij\")",
     "symptom": "rows and columns swapped"},
    {"name": "q2-absolute", "cell": "landscape-answer", "question": "landscape",
     "old": "(Q1 + Q2)", "new": "(Q2)",
     "symptom": "q2 is relative to link 1"},
    {"name": "squared-distance", "cell": "landscape-answer", "question": "landscape",
     "old": "return np.hypot(x - target[0], y - target[1])", "new": "return (x - target[0]) ** 2 + (y - target[1]) ** 2",
     "symptom": "squared distances"},
    # Question 2: singular poses of the arm with a tool offset
    {"name": "the-chapters-answer", "cell": "singular-answer", "question": "singular",
     "old": None, "new": "def singular_elbows(l1, l2, tip):\n    return [0.0, np.pi]\n",
     "symptom": "without its tool"},
    {"name": "offset-sign", "cell": "singular-answer", "question": "singular",
     "old": "offset = np.arctan2(tip[1], l2 + tip[0])", "new": "offset = -np.arctan2(tip[1], l2 + tip[0])",
     "symptom": "the offset angle has the wrong sign"},
    {"name": "degrees", "cell": "singular-answer", "question": "singular",
     "old": "return sorted(wrap_angle(np.array([-offset, np.pi - offset])).tolist())",
     "new": "return sorted(np.rad2deg(wrap_angle(np.array([-offset, np.pi - offset]))).tolist())",
     "symptom": "in degrees"},
    {"name": "copied-from-the-example", "cell": "singular-answer", "question": "singular",
     "old": None, "new": "def singular_elbows(l1, l2, tip):\n    return [-0.3588, 2.7828]\n",
     "symptom": "those are the elbows of the example"},
    # Question 3: the costliest direction
    {"name": "easiest-direction", "cell": "worst-answer", "question": "worst",
     "old": "return U[:, -1], 1.0 / s[-1]", "new": "return U[:, 0], 1.0 / s[0]",
     "symptom": "the direction in which the end moves most easily"},
    {"name": "joint-space-direction", "cell": "worst-answer", "question": "worst",
     "old": "return U[:, -1], 1.0 / s[-1]", "new": "return Vt[-1], 1.0 / s[-1]",
     "symptom": "a direction of joint motion"},
    {"name": "end-motion-per-joint-motion", "cell": "worst-answer", "question": "worst",
     "old": "return U[:, -1], 1.0 / s[-1]", "new": "return U[:, -1], s[-1]",
     "symptom": "its inverse"},
    {"name": "condition-number", "cell": "worst-answer", "question": "worst",
     "old": "return U[:, -1], 1.0 / s[-1]", "new": "return U[:, -1], s[0] / s[-1]",
     "symptom": "condition number"},
    {"name": "ratio-in-degrees", "cell": "worst-answer", "question": "worst",
     "old": "return U[:, -1], 1.0 / s[-1]", "new": "return U[:, -1], np.rad2deg(1.0 / s[-1])",
     "symptom": "in degrees"},
    # Question 4: amplification_growth near the edge
    {"name": "like-one-over-d", "cell": "growth-answer", "question": "growth",
     "old": "    return float(cost(d_near) / cost(d_far))", "new": "    return d_far / d_near",
     "symptom": "growing like 1 / d:"},
    {"name": "like-one-over-d-squared", "cell": "growth-answer", "question": "growth",
     "old": "    return float(cost(d_near) / cost(d_far))", "new": "    return (d_far / d_near) ** 2",
     "symptom": "like 1 / d^2"},
]
