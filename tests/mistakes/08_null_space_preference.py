"""Plausible wrong answers for solutions/08-null-space-preference.ipynb (see README.md)."""

NOTEBOOK = "08-null-space-preference"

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
    # Question 1: null_space_basis
    {"name": "basis-reduced-svd", "cell": "preference-answer", "question": "preference",
     "old": "np.linalg.svd(J)", "new": "np.linalg.svd(J, full_matrices=False)", "symptom": "the reduced SVD"},
    {"name": "basis-as-rows", "cell": "preference-answer", "question": "preference",
     "old": "return Vt[r:].T", "new": "return Vt[r:]", "symptom": "as rows"},
    {"name": "basis-columns-of-Vt", "cell": "preference-answer", "question": "preference",
     "old": "return Vt[r:].T", "new": "return Vt[:, r:]", "symptom": "columns of V^T"},
    {"name": "basis-rank-without-rcond", "cell": "preference-answer", "question": "preference",
     "old": "r = int(np.sum(s > rcond * s[0]))", "new": "r = int(np.sum(s > 1e-12 * s[0]))",
     "symptom": "counts every non-zero s_i"},
    {"name": "basis-full-rank-assumed", "cell": "preference-answer", "question": "preference",
     "old": "r = int(np.sum(s > rcond * s[0])) if s.size and s[0] > 0 else 0", "new": "r = J.shape[0]",
     "symptom": "assumes r = m"},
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
