"""Plausible wrong answers for solutions/07-joint-limits.ipynb (see README.md)."""

NOTEBOOK = "07-joint-limits"

MISTAKES = [
    # Question 1: limited_step
    {"name": "limits-clip", "cell": "limits-answer", "question": "limits",
     "old": "        removed |= leaving\n        J[:, leaving] = 0.0",
     "new": "        return np.clip(q + L, lo, hi) - q",
     "symptom": "clipped into the limits"},
    {"name": "limits-one-pass", "cell": "limits-answer", "question": "limits",
     "old": "        if not leaving.any():\n", "new": "        if not leaving.any() or removed.any():\n",
     "symptom": "the others were not checked again"},
    {"name": "limits-without-q", "cell": "limits-answer", "question": "limits",
     "old": "(q + L < lo) | (q + L > hi)", "new": "(L < lo) | (L > hi)",
     "symptom": "q counts"},
    {"name": "limits-J-modified", "cell": "limits-answer", "question": "limits",
     "old": "J = np.array(J, dtype=float)  # a copy", "new": "J = np.asarray(J, dtype=float)  # no copy",
     "symptom": "changed its argument J"},
    # Question 2: limited_preference_step
    {"name": "pref-removed-joint-not-forced", "cell": "limits-pref-answer", "question": "limits-pref",
     "old": "        L[~free] = 0.0\n", "new": "",
     "symptom": "force l_i = 0 after adding the preference"},
    {"name": "pref-forced-before-the-preference", "cell": "limits-pref-answer", "question": "limits-pref",
     "old": "        L = J_plus @ E + (J_plus @ J_free - np.eye(q.size)) @ C\n        L[~free] = 0.0\n",
     "new": "        L = J_plus @ E\n        L[~free] = 0.0\n        L = L + (J_plus @ J_free - np.eye(q.size)) @ C\n",
     "symptom": "force l_i = 0 after adding the preference"},
    {"name": "pref-full-projector", "cell": "limits-pref-answer", "question": "limits-pref",
     "old": "(J_plus @ J_free - np.eye(q.size))", "new": "(np.linalg.pinv(J, rcond=rcond) @ J - np.eye(q.size))",
     "symptom": "your preference moves the end point"},
    {"name": "pref-sign-of-C", "cell": "limits-pref-answer", "question": "limits-pref",
     "old": "(q - np.asarray(q_pref, dtype=float))", "new": "(np.asarray(q_pref, dtype=float) - q)",
     "symptom": "pushes q away from q_pref"},
    # Question 3: limit_order
    {"name": "order-one-based", "cell": "order-answer", "question": "order",
     "old": "    return order\n", "new": "    return [joint + 1 for joint in order]\n",
     "symptom": "numbered from 0"},
    {"name": "order-last-time", "cell": "order-answer", "question": "order",
     "old": "for record in result.history:", "new": "for record in reversed(result.history):",
     "symptom": "for the last time"},
    # Question 4: strategy_ranking
    {"name": "strategy-clip-first", "cell": "strategy-answer", "question": "strategy",
     "old": "    return sorted(residuals, key=residuals.get)",
     "new": '    return ["clip", "resolve", "freeze"]',
     "symptom": "clip ranked first"},
    {"name": "strategy-clip-of-L", "cell": "strategy-answer", "question": "strategy",
     "old": '"clip": np.clip(q + L_plain, lo, hi) - q,', "new": '"clip": np.clip(L_plain, lo, hi),',
     "symptom": "clip ranked first"},
    {"name": "strategy-largest-first", "cell": "strategy-answer", "question": "strategy",
     "old": "    return sorted(residuals, key=residuals.get)",
     "new": "    return sorted(residuals, key=residuals.get, reverse=True)",
     "symptom": "least-squares step"},
]
