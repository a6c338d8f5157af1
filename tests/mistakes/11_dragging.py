"""Plausible wrong answers for solutions/11-dragging.ipynb (see README.md)."""

NOTEBOOK = "11-dragging"

SCREEN_SPACE = '''def drag_along_axis(anchor, axis, from_px, to_px, modelview, projection, viewport):
    A = np.asarray(anchor, dtype=float)
    u = np.asarray(axis, dtype=float)
    u = u / np.linalg.norm(u)
    a = project(A, modelview, projection, viewport)[:2]
    b = project(A + 1e-3 * u, modelview, projection, viewport)[:2]
    s = (b - a) / 1e-3                          # pixels per unit along the axis, at A
    motion = np.asarray(to_px, dtype=float) - np.asarray(from_px, dtype=float)
    return A + (motion @ s) / (s @ s) * u
'''

SCREEN_PLANE_PROJECTED = '''def drag_along_axis(anchor, axis, from_px, to_px, modelview, projection, viewport):
    A = np.asarray(anchor, dtype=float)
    u = np.asarray(axis, dtype=float)
    u = u / np.linalg.norm(u)
    x, y, z = project(A, modelview, projection, viewport)
    dx, dy = np.asarray(to_px, dtype=float) - np.asarray(from_px, dtype=float)
    moved = unproject([x + dx, y + dy, z], modelview, projection, viewport)   # parallel to the screen
    return A + ((moved - A) @ u) * u                                          # then onto the axis
'''

MISTAKES = [
    # Question 1: press_grab
    {"name": "grab-from-the-wrong-end", "cell": "pull-answer", "question": "pull",
     "old": "A, B = chain.point_on_link(q, i, 0.0), chain.point_on_link(q, i, 1.0)",
     "new": "A, B = chain.point_on_link(q, i, 1.0), chain.point_on_link(q, i, 0.0)",
     "symptom": "measured from the link's start"},
    {"name": "grab-length-not-fraction", "cell": "pull-answer", "question": "pull",
     "old": "(point - A) @ AB / (AB @ AB)", "new": "(point - A) @ AB / np.linalg.norm(AB)",
     "symptom": "a length along the link"},
    {"name": "grab-line-distance", "cell": "pull-answer", "question": "pull",
     "old": "        distance = np.linalg.norm(A + s * AB - point)\n",
     "new": "        distance = np.linalg.norm(A + ((point - A) @ AB / (AB @ AB) if AB @ AB > 0 else 0.0) * AB - point)\n",
     "symptom": "as an infinite line"},
    {"name": "grab-s-not-clamped", "cell": "pull-answer", "question": "pull",
     "old": "            best = (distance, i, s)\n",
     "new": "            best = (distance, i, float((point - A) @ AB / (AB @ AB)) if AB @ AB > 0 else 0.0)\n",
     "symptom": "outside the link"},
    {"name": "grab-nearest-joint", "cell": "pull-answer", "question": "pull",
     "old": "        distance = np.linalg.norm(A + s * AB - point)\n",
     "new": "        distance = min(np.linalg.norm(A - point), np.linalg.norm(B - point))\n",
     "symptom": "the link with the nearest joint"},
    # Question 2: one_pixel
    {"name": "pixel-distance-for-depth", "cell": "pixel-answer", "question": "pixel",
     "old": "depth = -(camera[0] @ np.append(A, 1.0))[2]", "new": "depth = np.linalg.norm(np.asarray(A) - np.asarray(eye))",
     "symptom": "distance from the eye"},
    {"name": "pixel-degrees-in-tan", "cell": "pixel-answer", "question": "pixel",
     "old": "np.tan(np.deg2rad(fovy_deg) / 2)", "new": "np.tan(fovy_deg / 2)",
     "symptom": "taken in radians"},
    {"name": "pixel-whole-field-of-view", "cell": "pixel-answer", "question": "pixel",
     "old": "np.tan(np.deg2rad(fovy_deg) / 2)", "new": "np.tan(np.deg2rad(fovy_deg))",
     "symptom": "the whole angle"},
    # Question 3: drag_along_axis
    {"name": "axis-press-offset-lost", "cell": "axis-answer", "question": "axis",
     "old": "return A + (end - start) * u", "new": "return A + end * u",
     "symptom": "must not jump"},
    {"name": "axis-raw-axis-length", "cell": "axis-answer", "question": "axis",
     "old": "return A + (end - start) * u", "new": "return A + (end - start) * np.asarray(axis, dtype=float)",
     "symptom": "normalise the axis"},
    {"name": "axis-screen-space-scale", "cell": "axis-answer", "question": "axis", "old": None, "new": SCREEN_SPACE,
     "symptom": "not under the mouse"},
    {"name": "axis-screen-plane-then-projected", "cell": "axis-answer", "question": "axis", "old": None,
     "new": SCREEN_PLANE_PROJECTED, "symptom": "not under the mouse"},
    # Question 4: pull_with_pinned_end
    {"name": "pinned-clamp-with-max-L", "cell": "pinned-answer", "question": "pinned",
     "old": "biggest = np.max(np.abs(L))", "new": "biggest = np.max(L)",
     "symptom": "a negative entry counts"},
    {"name": "pinned-end-point-not-pinned", "cell": "pinned-answer", "question": "pinned",
     "old": "    E = np.concatenate([np.asarray(target, dtype=float) - chain.point_on_link(q, i, s),\n"
            "                        np.asarray(pin, dtype=float) - chain.end_point(q)])\n"
            "    J = np.vstack([chain.jacobian_at(q, i, s), chain.jacobian(q)])\n",
     "new": "    E = np.asarray(target, dtype=float) - chain.point_on_link(q, i, s)\n"
            "    J = chain.jacobian_at(q, i, s)\n",
     "symptom": "the end point moved"},
    {"name": "pinned-pin-error-sign", "cell": "pinned-answer", "question": "pinned",
     "old": "np.asarray(pin, dtype=float) - chain.end_point(q)", "new": "chain.end_point(q) - np.asarray(pin, dtype=float)",
     "symptom": "towards pin"},
    {"name": "pinned-pin-ignored", "cell": "pinned-answer", "question": "pinned",
     "old": "np.asarray(pin, dtype=float) - chain.end_point(q)", "new": "np.zeros(chain.dim)",
     "symptom": "towards pin"},
]
