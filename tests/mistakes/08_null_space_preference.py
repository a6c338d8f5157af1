"""Plausible wrong answers for solutions/08-null-space-preference.ipynb (see README.md)."""

NOTEBOOK = "08-null-space-preference"

WEIGHTS_AFTER_PROJECTION = '''def preference_step(J, E, q, q_pref, weights, rcond=1e-3):
    J = np.asarray(J, dtype=float)
    J_plus = np.linalg.pinv(J, rcond=rcond)
    N = J_plus @ J - np.eye(J.shape[1])
    return J_plus @ np.asarray(E, dtype=float) + np.asarray(weights) * (N @ (np.asarray(q) - np.asarray(q_pref)))
'''

CENTRING_NAIVE = '''def centring_step(J, E, q, limits, weights, rcond=1e-3):
    lo, hi = np.asarray(limits, dtype=float).T
    centre, half = (lo + hi) / 2, (hi - lo) / 2
    return preference_step(J, E, q, centre, np.asarray(weights, dtype=float) / half**2, rcond)
'''

LECTURE_FORM_NAN = '''def lecture_form(chain, centring_weights):
    lo, hi = chain.limits.T
    limited = np.isfinite(lo) & np.isfinite(hi)
    half = np.where(limited, (hi - lo) / 2, 1.0)
    return {"q_pref": (lo + hi) / 2, "weights": np.where(limited, centring_weights / half**2, 0.0)}
'''

MISTAKES = [
    # Question 1: preference_step (the first generation let both sign mistakes through)
    {"name": "preference-projector-sign", "cell": "preference-answer", "question": "preference",
     "old": "(J_plus @ J - np.eye(J.shape[1]))", "new": "(np.eye(J.shape[1]) - J_plus @ J)",
     "symptom": "moves q away from q_pref"},
    {"name": "preference-C-sign", "cell": "preference-answer", "question": "preference",
     "old": "(np.asarray(q, dtype=float) - np.asarray(q_pref, dtype=float))",
     "new": "(np.asarray(q_pref, dtype=float) - np.asarray(q, dtype=float))",
     "symptom": "moves q away from q_pref"},
    {"name": "preference-weights-after-projection", "cell": "preference-answer", "question": "preference",
     "old": None, "new": WEIGHTS_AFTER_PROJECTION,
     "symptom": "weights were applied after the projection"},
    {"name": "preference-no-rcond", "cell": "preference-answer", "question": "preference",
     "old": "np.linalg.pinv(J, rcond=rcond)", "new": "np.linalg.pinv(J)",
     "symptom": "untruncated"},
    # Question 2: centring_step
    {"name": "centring-not-normalised", "cell": "centring-answer", "question": "centring",
     "old": "np.asarray(weights, dtype=float) / half**2", "new": "np.asarray(weights, dtype=float)",
     "symptom": "measured in half-ranges"},
    {"name": "centring-divided-by-h", "cell": "centring-answer", "question": "centring",
     "old": "np.asarray(weights, dtype=float) / half**2", "new": "np.asarray(weights, dtype=float) / half",
     "symptom": "not by h_i"},
    {"name": "centring-free-joints-nan", "cell": "centring-answer", "question": "centring",
     "old": None, "new": CENTRING_NAIVE,
     "symptom": "has no centre"},
    {"name": "centring-sign", "cell": "centring-answer", "question": "centring",
     "old": "preference_step(J, E, q, centre, w, rcond)", "new": "preference_step(J, E, q, 2 * q - centre, w, rcond)",
     "symptom": "away from the centre"},
    # Question 3: lecture_form
    {"name": "lecture-form-over-h", "cell": "lecture-form-answer", "question": "lecture-form",
     "old": "centring_weights, dtype=float) / half**2", "new": "centring_weights, dtype=float) / half",
     "symptom": "not w_i / h_i"},
    {"name": "lecture-form-lower-bound", "cell": "lecture-form-answer", "question": "lecture-form",
     "old": '"q_pref": np.where(limited, (lo + hi) / 2, 0.0)', "new": '"q_pref": np.where(limited, lo, 0.0)',
     "symptom": "lower bounds"},
    {"name": "lecture-form-nan", "cell": "lecture-form-answer", "question": "lecture-form",
     "old": None, "new": LECTURE_FORM_NAN,
     "symptom": "finite numbers"},
    # Question 4: elbow_ranking
    {"name": "elbow-largest-first", "cell": "elbow-answer", "question": "elbow",
     "old": "    return sorted(distance, key=distance.get)",
     "new": "    return sorted(distance, key=distance.get, reverse=True)",
     "symptom": "smallest first"},
    {"name": "elbow-signed", "cell": "elbow-answer", "question": "elbow",
     "old": "distance[name] = abs(result.q[1] - centre[1]) / half[1]",
     "new": "distance[name] = (result.q[1] - centre[1]) / half[1]",
     "symptom": "absolute value"},
    {"name": "elbow-wrong-joint", "cell": "elbow-answer", "question": "elbow",
     "old": "distance[name] = abs(result.q[1] - centre[1]) / half[1]",
     "new": "distance[name] = abs(result.q[2] - centre[2]) / half[2]",
     "symptom": "the elbow is joint 1"},
]
