"""Plausible wrong answers for solutions/12-animation.ipynb (see README.md)."""

NOTEBOOK = "12-animation"

WRAP = "    dQ = np.where(chain.revolute, wrap_angle(dQ), dQ)\n"
SHORT_WAY = "    steps = np.where(chain.revolute, wrap_angle(steps), steps)          # the short way for revolute joints\n"
INTERP = "    return np.column_stack([np.interp(times, key_times, continuous[:, j]) for j in range(keys.shape[1])])"

MISTAKES = [
    # Question 1: largest_jumps
    {"name": "jumps-not-wrapped", "cell": "jumps-answer", "question": "jumps", "old": WRAP, "new": "",
     "symptom": "were not wrapped"},
    {"name": "jumps-prismatic-wrapped", "cell": "jumps-answer", "question": "jumps", "old": WRAP,
     "new": "    dQ = wrap_angle(dQ)\n", "symptom": "a prismatic joint was wrapped too"},
    {"name": "jumps-mod-two-pi", "cell": "jumps-answer", "question": "jumps", "old": WRAP,
     "new": "    dQ = np.where(chain.revolute, np.mod(dQ, 2 * np.pi), dQ)\n", "symptom": "np.mod"},
    {"name": "jumps-in-degrees", "cell": "jumps-answer", "question": "jumps",
     "old": "return np.abs(dQ).max(axis=1) if", "new": "return np.degrees(np.abs(dQ).max(axis=1)) if",
     "symptom": "in degrees"},
    # Question 2: pose_at
    {"name": "keys-long-way-round", "cell": "keys-answer", "question": "keys", "old": SHORT_WAY, "new": "",
     "symptom": "the long way round"},
    {"name": "keys-prismatic-wrapped", "cell": "keys-answer", "question": "keys", "old": SHORT_WAY,
     "new": "    steps = wrap_angle(steps)\n", "symptom": "must not be wrapped"},
    {"name": "keys-result-wrapped-afterwards", "cell": "keys-answer", "question": "keys", "old": INTERP,
     "new": "    out = np.column_stack([np.interp(times, key_times, keys[:, j]) for j in range(keys.shape[1])])\n"
            "    return np.where(chain.revolute, wrap_angle(out), out)",
     "symptom": "the long way round"},
    # Question 3: follow_with_preference
    {"name": "preference-stops-at-small-E", "cell": "preference-answer", "question": "preference",
     "old": "            if np.linalg.norm(E) < tol and np.max(np.abs(L)) < tol:",
     "new": "            if np.linalg.norm(E) < tol:",
     "symptom": "before the preference"},
    {"name": "preference-projector-sign", "cell": "preference-answer", "question": "preference",
     "old": "(J_pinv @ J - np.eye(chain.n)) @ (weight * (q - q_pref))",
     "new": "(np.eye(chain.n) - J_pinv @ J) @ (weight * (q - q_pref))",
     "symptom": "pushes away from q_pref"},
    {"name": "preference-not-projected", "cell": "preference-answer", "question": "preference",
     "old": "(J_pinv @ J - np.eye(chain.n)) @ (weight * (q - q_pref))", "new": "- weight * (q - q_pref)",
     "symptom": "projected into the null space"},
    # Question 4: loop_drift
    {"name": "drift-in-radians", "cell": "drift-answer", "question": "drift",
     "old": '"drift_deg": change(one[0], one[-1])', "new": '"drift_deg": np.deg2rad(change(one[0], one[-1]))',
     "symptom": "in radians"},
    {"name": "drift-after-three-loops", "cell": "drift-answer", "question": "drift",
     "old": "    one = warm_loop(frames_of(frames), np.asarray(q_start, dtype=float))\n",
     "new": "    one = warm_loop(frames_of(frames), np.asarray(q_start, dtype=float))\n"
            "    for _ in range(2):\n        one = np.vstack([one[:1], warm_loop(frames_of(frames), one[-1])])\n",
     "symptom": "that is the drift after three loops"},
    {"name": "drift-claim-rounding", "cell": "drift-answer", "question": "drift",
     "old": '"claim": "c"', "new": '"claim": "a"',
     "symptom": "with tol = 1e-10"},
]
