"""Plausible wrong answers for solutions/06-pseudo-inverse-svd.ipynb (see README.md)."""

NOTEBOOK = "06-pseudo-inverse-svd"

MISTAKES = [
    # Question 1: truncated_pinv
    {"name": "pinv-absolute-threshold", "cell": "pinv-answer", "question": "pinv",
     "old": "keep = (s > 0) & (s >= rcond * s[0]) if s.size else s > 0", "new": "keep = (s > 0) & (s >= rcond)",
     "symptom": "nothing was truncated, or s_i was compared with rcond itself"},
    {"name": "pinv-no-truncation", "cell": "pinv-answer", "question": "pinv",
     "old": "keep = (s > 0) & (s >= rcond * s[0]) if s.size else s > 0", "new": "keep = s > 0",
     "symptom": "nothing was truncated, or s_i was compared with rcond itself"},
    {"name": "pinv-u-and-v-swapped", "cell": "pinv-answer", "question": "pinv",
     "old": "return Vt.T @ (s_inv[:, None] * U.T)", "new": "return U @ (s_inv[:, None] * Vt)",
     "symptom": "rows and columns swapped"},
    # Question 2: damped_step
    {"name": "damped-lambda-not-squared", "cell": "damped-answer", "question": "damped",
     "old": "damping**2 * np.diag(w)", "new": "damping * np.diag(w)",
     "symptom": "damping squared"},
    {"name": "damped-weights-ignored", "cell": "damped-answer", "question": "damped",
     "old": "damping**2 * np.diag(w)", "new": "damping**2 * np.eye(len(w))",
     "symptom": "weights were left out"},
    {"name": "damped-weights-inverted", "cell": "damped-answer", "question": "damped",
     "old": "damping**2 * np.diag(w)", "new": "damping**2 * np.diag(1 / w)",
     "symptom": "must make joint i move less"},
    # Question 3: truncation_residuals
    {"name": "truncation-why-a", "cell": "truncation-answer", "question": "truncation",
     "old": '"why": "b"', "new": '"why": "a"',
     "symptom": "is J singular"},
    {"name": "truncation-residuals-swapped", "cell": "truncation-answer", "question": "truncation",
     "old": "L_t, L_e = truncated_pinv", "new": "L_e, L_t = truncated_pinv",
     "symptom": "that is the residual of the exact step"},
    # Question 4: truncation_angle
    {"name": "threshold-in-radians", "cell": "threshold-answer", "question": "threshold",
     "old": "    return 0.5 * (lo + hi)", "new": "    return np.deg2rad(0.5 * (lo + hi))",
     "symptom": "in radians"},
    {"name": "threshold-absolute", "cell": "threshold-answer", "question": "threshold",
     "old": "return s[1] / s[0]", "new": "return s[1]",
     "symptom": "absolute threshold"},
    {"name": "threshold-determinant", "cell": "threshold-answer", "question": "threshold",
     "old": "return s[1] / s[0]", "new": "return s[1] * s[0]",
     "symptom": "det J"},
]
