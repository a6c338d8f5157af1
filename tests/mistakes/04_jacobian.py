"""Plausible wrong answers to exercises 04 (the Jacobian); see README.md."""

NOTEBOOK = "04-jacobian"

MISTAKES = [
    # Question 1: central finite differences
    {"name": "forward-difference", "cell": "finite-differences-answer", "question": "finite-differences",
     "old": "(chain.end_point(q + step) - chain.end_point(q - step)) / (2 * h)",
     "new": "(chain.end_point(q + step) - chain.end_point(q)) / h",
     "symptom": "this is the forward difference"},
    {"name": "divided-by-h", "cell": "finite-differences-answer", "question": "finite-differences",
     "old": "/ (2 * h)", "new": "/ h",
     "symptom": "2 times the expected value"},
    {"name": "perturbs-the-callers-q", "cell": "finite-differences-answer", "question": "finite-differences",
     "old": '''        step = np.zeros_like(q)
        step[j] = h
        columns.append((chain.end_point(q + step) - chain.end_point(q - step)) / (2 * h))
''', "new": '''        q[j] += h
        forward = chain.end_point(q)
        q[j] -= 2 * h
        columns.append((forward - chain.end_point(q)) / (2 * h))
''',
     "symptom": "changed its argument q in place"},
    {"name": "columns-as-rows", "cell": "finite-differences-answer", "question": "finite-differences",
     "old": "np.stack(columns, axis=1)", "new": "np.stack(columns, axis=0)",
     "symptom": "rows and columns swapped"},
    # Question 2: the Jacobian of a point of link i
    {"name": "lever-to-the-end-point", "cell": "jacobian-at-answer", "question": "jacobian-at",
     "old": "point = (1 - s) * joints[i] + s * joints[i + 1]", "new": "point = joints[-1]",
     "symptom": "that lever arm goes to the end point"},
    {"name": "joints-after-the-link", "cell": "jacobian-at-answer", "question": "jacobian-at",
     "old": "enumerate(chain.joints[: i + 1])", "new": "enumerate(chain.joints)",
     "symptom": "its column must be 0"},
    {"name": "own-slide-not-scaled", "cell": "jacobian-at-answer", "question": "jacobian-at",
     "old": "J[:, j] = (s if j == i else 1.0) * axis[:d]", "new": "J[:, j] = axis[:d]",
     "symptom": "moves by s per unit of the slide"},
    {"name": "axes-in-model-coordinates", "cell": "jacobian-at-answer", "question": "jacobian-at",
     "old": "axis = R @ joint.axis", "new": "axis = np.asarray(joint.axis)",
     "symptom": "this uses the axis in the joint's own frame"},
    # Question 3: orientation rows
    {"name": "orientation-rows-first", "cell": "full-jacobian-answer", "question": "full-jacobian",
     "old": "np.vstack([jacobian_at(chain, q, chain.n - 1, 1.0), turning])",
     "new": "np.vstack([turning, jacobian_at(chain, q, chain.n - 1, 1.0)])",
     "symptom": "puts the orientation rows first"},
    {"name": "slides-turn-the-end", "cell": "full-jacobian-answer", "question": "full-jacobian",
     "old": "if joint.is_revolute:  # a slide moves the end without turning it", "new": "if True:",
     "symptom": "a slide moves the end without turning it"},
    {"name": "every-2d-joint-turns-counterclockwise", "cell": "full-jacobian-answer", "question": "full-jacobian",
     "old": "turning[:, j] = axis[2] if d == 2 else axis", "new": "turning[:, j] = 1.0 if d == 2 else axis",
     "symptom": "clockwise"},
    {"name": "orientation-axes-in-model-coordinates", "cell": "full-jacobian-answer", "question": "full-jacobian",
     "old": "axis = R @ joint.axis", "new": "axis = np.asarray(joint.axis)",
     "symptom": "this is the axis in the joint's own frame"},
    # Question 4: best_step
    {"name": "smaller-is-better", "cell": "best-step-answer", "question": "best-step",
     "old": "    return steps[int(np.argmin(errors))]", "new": "    return min(steps)",
     "symptom": "smaller is not always better"},
    {"name": "the-forward-difference-step", "cell": "best-step-answer", "question": "best-step",
     "old": "    return steps[int(np.argmin(errors))]", "new": "    return min(steps, key=lambda h: abs(np.log10(h) + 8))",
     "symptom": "best step of a forward difference"},
]
