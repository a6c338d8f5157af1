"""Plausible wrong answers for solutions/10-selection.ipynb (see README.md)."""

NOTEBOOK = "10-selection"

BOX_OF_BOXES = '''def subtree_bounds(node):
    T = np.asarray(node.transform, dtype=float)
    R, t = T[:3, :3], T[:3, 3]
    lows, highs = [], []

    def add_box(lo, hi):
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        moved = corners @ R.T + t
        lows.append(moved.min(axis=0))
        highs.append(moved.max(axis=0))

    for prim in node.primitives:
        if isinstance(prim, Sphere):
            c = R @ prim.center + t
            lows.append(c - prim.radius)
            highs.append(c + prim.radius)
        elif isinstance(prim, Capsule):
            ends = np.array([R @ prim.a + t, R @ prim.b + t])
            lows.append(ends.min(axis=0) - prim.radius)
            highs.append(ends.max(axis=0) + prim.radius)
        else:
            add_box(prim.lo, prim.hi)
    for child in node.children:
        box = subtree_bounds(child)             # in this node's coordinates: box it again
        if box is not None:
            add_box(*box)
    if not lows:
        return None
    return np.min(lows, axis=0), np.max(highs, axis=0)
'''

MISTAKES = [
    # Question 1: unproject
    {"name": "unproject-M-P-order", "cell": "unproject-answer", "question": "unproject",
     "old": "np.asarray(projection, dtype=float) @ np.asarray(modelview, dtype=float)",
     "new": "np.asarray(modelview, dtype=float) @ np.asarray(projection, dtype=float)",
     "symptom": "this undoes M P"},
    {"name": "unproject-no-perspective-divide", "cell": "unproject-answer", "question": "unproject",
     "old": "return p[:3] / p[3]", "new": "return p[:3]",
     "symptom": "the perspective divide"},
    {"name": "unproject-viewport-offset-ignored", "cell": "unproject-answer", "question": "unproject",
     "old": "2 * (x - vx) / vw - 1, 2 * (y - vy) / vh - 1", "new": "2 * x / vw - 1, 2 * y / vh - 1",
     "symptom": "was not subtracted"},
    {"name": "unproject-zwin-as-ndc", "cell": "unproject-answer", "question": "unproject",
     "old": "2 * z - 1, 1.0", "new": "z, 1.0",
     "symptom": "zwin was used as z_ndc"},
    # Question 2: depth_facts
    {"name": "depth-straight-line-guess", "cell": "depth-answer", "question": "depth",
     "old": '"half": float(-on_axis[2])', "new": '"half": (near + far) / 2',
     "symptom": "straight-line guess"},
    {"name": "depth-half-at-zndc-half", "cell": "depth-answer", "question": "depth",
     "old": "on_axis = unproject([320, 240, 0.5], *camera)", "new": "on_axis = unproject([320, 240, 0.75], *camera)",
     "symptom": "zwin = 0.75"},
    {"name": "depth-zndc-for-zwin", "cell": "depth-answer", "question": "depth",
     "old": '"zwin": float(project([0.0, 0.0, -distance], *camera)[2])',
     "new": '"zwin": 2 * float(project([0.0, 0.0, -distance], *camera)[2]) - 1',
     "symptom": "that is z_ndc"},
    # Question 3: subtree_bounds
    {"name": "bounds-box-of-boxes", "cell": "bounds-answer", "question": "bounds", "old": None, "new": BOX_OF_BOXES,
     "symptom": "is larger"},
    {"name": "bounds-sphere-corners", "cell": "bounds-answer", "question": "bounds",
     "old": "            if isinstance(prim, Sphere):\n                points, pad = (R @ prim.center + t)[None], prim.radius\n",
     "new": "            if isinstance(prim, Sphere):\n                c, r = prim.center, prim.radius\n"
            "                corners = np.array([[x, y, z] for x in (c[0] - r, c[0] + r) for y in (c[1] - r, c[1] + r)\n"
            "                                    for z in (c[2] - r, c[2] + r)])\n"
            "                points, pad = corners @ R.T + t, 0.0\n",
     "symptom": "is larger"},
    {"name": "bounds-in-local-coordinates", "cell": "bounds-answer", "question": "bounds",
     "old": "visit(node, np.eye(4))", "new": "visit(node, np.linalg.inv(np.asarray(node.transform, dtype=float)))",
     "symptom": "in the node's own coordinates"},
    {"name": "bounds-no-grandchildren", "cell": "bounds-answer", "question": "bounds",
     "old": "        for child in n.children:\n            visit(child, to_top)",
     "new": "        for child in (n.children if n is node else ()):\n            visit(child, to_top)",
     "symptom": "every child"},
    # Question 4: hit_records
    {"name": "records-one-per-primitive", "cell": "records-answer", "question": "records",
     "old": "                zmin, zmax = (low, high) if zmin is None else (min(zmin, low), max(zmax, high))\n",
     "new": "                zmin, zmax = (low, high) if zmin is None else (min(zmin, low), max(zmax, high))\n"
            "                write_record()\n",
     "symptom": "one per primitive hit"},
    {"name": "records-no-final-record", "cell": "records-answer", "question": "records",
     "old": "    write_record()                              # glRenderMode(GL_RENDER)\n", "new": "",
     "symptom": "the last record is missing"},
    {"name": "records-names-after-the-change", "cell": "records-answer", "question": "records",
     "old": "        write_record()                          # the stack is about to change\n"
            "        if op == \"init\":",
     "new": "        if op == \"init\":",
     "symptom": "before the push, pop or load"},
    {"name": "records-float-depths", "cell": "records-answer", "question": "records",
     "old": "int(round(zmin * depth_max)), int(round(zmax * depth_max))", "new": "zmin, zmax",
     "symptom": "unsigned 32-bit integers"},
    {"name": "records-load-on-empty-stack", "cell": "records-answer", "question": "records",
     "old": '        if op in ("load", "pop") and not stack:\n            raise ValueError(f"{op} on an empty name stack")\n',
     "new": "", "symptom": "should raise ValueError"},
]
