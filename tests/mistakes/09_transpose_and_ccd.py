"""Plausible wrong answers for solutions/09-transpose-and-ccd.ipynb (see README.md)."""

NOTEBOOK = "09-transpose-and-ccd"

MISTAKES = [
    # Question 1: step_along
    {"name": "step-along-no-length", "cell": "transpose-answer", "question": "transpose",
     "old": "return (E @ Jd) / (Jd @ Jd) * d", "new": "return d",
     "symptom": "the length alpha is missing"},
    {"name": "step-along-chapter-formula", "cell": "transpose-answer", "question": "transpose",
     "old": "return (E @ Jd) / (Jd @ Jd) * d", "new": "return (d @ d) / (Jd @ Jd) * d",
     "symptom": "only along d = J^T E"},
    {"name": "step-along-alpha-inverted", "cell": "transpose-answer", "question": "transpose",
     "old": "return (E @ Jd) / (Jd @ Jd) * d", "new": "return (Jd @ Jd) / (E @ Jd) * d",
     "symptom": "not the inverse"},
    {"name": "step-along-sign-lost", "cell": "transpose-answer", "question": "transpose",
     "old": "return (E @ Jd) / (Jd @ Jd) * d", "new": "return abs(E @ Jd) / (Jd @ Jd) * d",
     "symptom": "alpha lost its sign"},
    {"name": "step-along-no-zero-guard", "cell": "transpose-answer", "question": "transpose",
     "old": "    if Jd @ Jd == 0.0:                  # d moves nothing: no best length\n        return np.zeros(J.shape[1])\n",
     "new": "", "symptom": "NaN"},
    # Question 2: gain_analysis
    {"name": "gain-one-over-s-squared", "cell": "gain-answer", "question": "gain",
     "old": '"alpha_max": 2 / s[0] ** 2', "new": '"alpha_max": 1 / s[0] ** 2',
     "symptom": "converges up to twice it"},
    {"name": "gain-not-squared", "cell": "gain-answer", "question": "gain",
     "old": '"alpha_max": 2 / s[0] ** 2', "new": '"alpha_max": 2 / s[0]',
     "symptom": "squares"},
    {"name": "gain-buss-as-step-length", "cell": "gain-answer", "question": "gain",
     "old": '"buss": float(L @ g / (g @ g))', "new": '"buss": float(np.linalg.norm(L))',
     "symptom": "the length of the step"},
    {"name": "gain-why-the-cap", "cell": "gain-answer", "question": "gain",
     "old": '"why": "a"', "new": '"why": "c"',
     "symptom": "with no cap"},
    # Question 3: ccd_sweep with prismatic joints
    {"name": "ccd-prismatic-local-axis", "cell": "ccd-answer", "question": "ccd",
     "old": "            change = axis @ (target - end)       # closest point to the target on the line end + tau * axis\n"
            "            end = end + change * axis\n",
     "new": "            local = np.asarray(chain.joints[i].axis)\n"
            "            change = local @ (target - end)\n"
            "            end = end + change * local\n",
     "symptom": "axis in world coordinates"},
    {"name": "ccd-end-point-not-moved", "cell": "ccd-answer", "question": "ccd",
     "old": "            end = pivot + rot3(axis, change)[:3, :3] @ (end - pivot)\n", "new": "",
     "symptom": "move the end point with each joint"},
    {"name": "ccd-not-projected", "cell": "ccd-answer", "question": "ccd",
     "old": "            arm_, goal = arm_ - axis * (axis @ arm_), goal - axis * (axis @ goal)\n", "new": "",
     "symptom": "plane normal to the joint's world axis"},
    {"name": "ccd-first-joint-first", "cell": "ccd-answer", "question": "ccd",
     "old": "for i in reversed(range(chain.n)):", "new": "for i in range(chain.n):",
     "symptom": "from the last to the first"},
    {"name": "ccd-mutates-q", "cell": "ccd-answer", "question": "ccd",
     "old": "q = np.array(q, dtype=float)", "new": "q = np.asarray(q, dtype=float)",
     "symptom": "changed its argument"},
    # Question 4: best_angle_in_limits
    {"name": "limits-clip", "cell": "limits-answer", "question": "limits",
     "old": "    best = q_i + delta\n", "new": "    return float(np.clip(q_i + delta, lo, hi))\n",
     "symptom": "this is np.clip"},
    {"name": "limits-wrap-then-clip", "cell": "limits-answer", "question": "limits",
     "old": "    best = q_i + delta\n", "new": "    return float(np.clip(np.angle(np.exp(1j * (q_i + delta))), lo, hi))\n",
     "symptom": "wraps q_i + delta into (-pi, pi] and then clips"},
    {"name": "limits-first-of-two-optima", "cell": "limits-answer", "question": "limits",
     "old": "return float(min(inside, key=lambda angle: abs(angle - q_i)))", "new": "return float(inside[0])",
     "symptom": "take the shortest turn"},
]
