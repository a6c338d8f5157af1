"""Plausible wrong answers for solutions/05-iterative-solver.ipynb (see README.md)."""

NOTEBOOK = "05-iterative-solver"

MISTAKES = [
    # Question 1: clamp_step
    {"name": "clamp-in-place", "cell": "clamp-answer", "question": "clamp",
     "old": None,
     "new": "def clamp_step(L, max_step=DEFAULT_MAX_STEP):\n    L = np.asarray(L, dtype=float)\n"
            "    caps = np.broadcast_to(np.asarray(max_step, dtype=float), L.shape)\n"
            "    biggest = np.max(np.abs(L) / caps) if L.size else 0.0\n"
            "    if biggest > 1:\n        L /= biggest\n    return L\n",
     "symptom": "changed its argument"},
    {"name": "clamp-max-not-abs", "cell": "clamp-answer", "question": "clamp",
     "old": "    moving = L != 0\n    factor = min(1.0, float(np.min(caps[moving] / np.abs(L[moving])))) if moving.any() else 1.0\n"
            "    return L * factor\n",
     "new": "    k = int(np.argmax(L))\n    return L * min(1.0, caps[k] / L[k]) if L[k] > 0 else L\n",
     "symptom": "not by its largest absolute entry"},
    {"name": "clamp-clip-each-joint", "cell": "clamp-answer", "question": "clamp",
     "old": "    moving = L != 0\n    factor = min(1.0, float(np.min(caps[moving] / np.abs(L[moving])))) if moving.any() else 1.0\n"
            "    return L * factor\n",
     "new": "    return np.clip(L, -caps, caps)\n",
     "symptom": "clipped on its own"},
    {"name": "clamp-degrees", "cell": "clamp-answer", "question": "clamp",
     "old": "caps[moving] / np.abs(L[moving])", "new": "np.deg2rad(caps[moving]) / np.abs(L[moving])",
     "symptom": "already in radians"},
    {"name": "clamp-largest-joint-only", "cell": "clamp-answer", "question": "clamp",
     "old": "    moving = L != 0\n    factor = min(1.0, float(np.min(caps[moving] / np.abs(L[moving])))) if moving.any() else 1.0\n",
     "new": "    k = int(np.argmax(np.abs(L)))\n    factor = min(1.0, caps[k] / abs(L[k])) if L[k] else 1.0\n",
     "symptom": "only the joint with the largest |L_i|"},
    {"name": "clamp-smallest-cap-for-all", "cell": "clamp-answer", "question": "clamp",
     "old": "    moving = L != 0\n    factor = min(1.0, float(np.min(caps[moving] / np.abs(L[moving])))) if moving.any() else 1.0\n",
     "new": "    biggest = np.max(np.abs(L)) if L.size else 0.0\n    factor = min(1.0, np.min(caps) / biggest) if biggest else 1.0\n",
     "symptom": "the smallest cap was applied"},
    # Question 2: solve_ik
    {"name": "loop-extra-step-after-min-step", "cell": "ik-loop-answer", "question": "ik-loop",
     "old": '                reason = "stalled"\n                break\n'
            "        L = clamp_step(L, cap)\n        q = q + L\n        E = target - chain.end_point(q)\n"
            "        path.append(q)\n        errors.append(np.linalg.norm(E))\n        previous = L\n",
     "new": '                reason = "stalled"\n'
            "        L = clamp_step(L, cap)\n        q = q + L\n        E = target - chain.end_point(q)\n"
            "        path.append(q)\n        errors.append(np.linalg.norm(E))\n        previous = L\n"
            '        if reason == "stalled":  # the step below min_step is taken, then the loop stops\n'
            "            break\n",
     "symptom": "after the cap fell below min_step"},
    {"name": "loop-sign-of-E", "cell": "ik-loop-answer", "question": "ik-loop",
     "old": "np.linalg.pinv(J, rcond=rcond) @ E", "new": "np.linalg.pinv(J, rcond=rcond) @ -E",
     "symptom": "check the sign of E"},
    {"name": "loop-E-not-updated", "cell": "ik-loop-answer", "question": "ik-loop",
     "old": "        E = target - chain.end_point(q)\n", "new": "",
     "symptom": "updated at every step"},
    {"name": "loop-J-not-recomputed", "cell": "ik-loop-answer", "question": "ik-loop",
     "old": "    for _ in range(max_iter):\n        if errors[-1] < tol:\n            break\n        J = chain.jacobian(q)\n",
     "new": "    J = chain.jacobian(q)\n    for _ in range(max_iter):\n        if errors[-1] < tol:\n            break\n",
     "symptom": "is J recomputed"},
    {"name": "loop-no-swing-test", "cell": "ik-loop-answer", "question": "ik-loop",
     "old": "if previous is not None and L @ previous", "new": "if False and L @ previous",
     "symptom": "the arm swings"},
    # Question 3: choose_cap
    {"name": "cap-in-radians", "cell": "cap-choice-answer", "question": "cap-choice",
     "old": "    return max(passes)", "new": "    return np.deg2rad(max(passes))",
     "symptom": "in radians"},
    {"name": "cap-summed-travel", "cell": "cap-choice-answer", "question": "cap-choice",
     "old": "np.all(travels[cap] <= 1.1 * first)", "new": "travels[cap].sum() <= 1.1 * first.sum()",
     "symptom": "the rule is per problem"},
    {"name": "cap-fewest-iterations", "cell": "cap-choice-answer", "question": "cap-choice",
     "old": "    return max(passes)",
     "new": "    return min(caps_deg, key=lambda c: sum(len(r['errors']) for r in runs[c]))",
     "symptom": "fewest iterations"},
    {"name": "cap-copied-from-the-notebook", "cell": "cap-choice-answer", "question": "cap-choice",
     "old": None, "new": "def choose_cap(chain, starts, targets, caps_deg):\n    return 5\n",
     "symptom": "the cap of the notebook's problems"},
]
