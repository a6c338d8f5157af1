"""Plausible wrong answers for solutions/13-damped-least-squares.ipynb (see README.md)."""

NOTEBOOK = "13-damped-least-squares"

BRACKET = "    lo, hi = 0.0, np.linalg.norm(E) / (2 * max_norm)    # size(lo) > max_norm >= size(hi)\n"

MISTAKES = [
    # Question 1: dls_step
    {"name": "dls-lambda-not-squared", "cell": "dls-answer", "question": "dls",
     "old": "damping * np.eye(n)", "new": "np.sqrt(damping) * np.eye(n)", "symptom": "with the damping squared"},
    {"name": "dls-stacked-lambda-squared", "cell": "dls-answer", "question": "dls",
     "old": "damping * np.eye(n)", "new": "damping**2 * np.eye(n)", "symptom": "not lambda^2 I"},
    {"name": "dls-damping-left-out", "cell": "dls-answer", "question": "dls",
     "old": "damping * np.eye(n)", "new": "0.0 * np.eye(n)", "symptom": "the damping was left out"},
    {"name": "dls-normal-equations", "cell": "dls-answer", "question": "dls",
     "old": "    A = np.vstack([J, damping * np.eye(n)])\n    b = np.concatenate([E, np.zeros(n)])\n"
            "    return np.linalg.lstsq(A, b, rcond=1e-12)[0]\n",
     "new": "    return np.linalg.solve(J.T @ J + damping**2 * np.eye(n), J.T @ E)\n", "symptom": "the minimum-norm one"},
    # Question 2: damping_for_step
    {"name": "damping-worst-case-bound", "cell": "damping-answer", "question": "damping", "old": BRACKET,
     "new": BRACKET + "    return hi\n", "symptom": "worst-case bound"},
    {"name": "damping-largest-entry", "cell": "damping-answer", "question": "damping",
     "old": "        return np.linalg.norm(dls_step(J, E, lam))", "new": "        return np.max(np.abs(dls_step(J, E, lam)))",
     "symptom": "you bounded the largest |L_i|"},
    {"name": "damping-returns-lambda-squared", "cell": "damping-answer", "question": "damping",
     "old": "    return hi\n", "new": "    return hi**2\n", "symptom": "lambda^2 of the right damping"},
    # Question 3: sdls_step
    {"name": "sdls-no-final-clamp", "cell": "sdls-answer", "question": "sdls",
     "old": "    return clamp(L, gamma_max)\n", "new": "    return L\n",
     "symptom": "clamp the sum too"},
    {"name": "sdls-no-direction-bound", "cell": "sdls-answer", "question": "sdls",
     "old": "        L = L + clamp((u @ E) / s_i * v, gamma)\n", "new": "        L = L + (u @ E) / s_i * v\n",
     "symptom": "each direction needs its own bound"},
]
