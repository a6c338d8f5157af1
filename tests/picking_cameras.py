"""Random OpenGL cameras for the picking tests (test_picking_camera, _rays, _drag): a helper, not a test module."""


from course.picking.camera import frustum, look_at, ortho, perspective


def random_camera(rng, kind=None):
    """``(modelview, projection, viewport, near, far)`` of a random perspective, orthographic or frustum camera."""
    kind = kind or rng.choice(["persp", "ortho", "frustum"])
    eye = rng.uniform(-10, 10, 3)
    center = eye + rng.normal(size=3) * rng.uniform(0.5, 5)
    up = rng.normal(size=3)
    M = look_at(eye, center, up)
    near = rng.uniform(0.1, 2)
    far = near + rng.uniform(1, 50)
    if kind == "persp":
        P = perspective(rng.uniform(10, 120), rng.uniform(0.5, 2), near, far)
    elif kind == "ortho":
        w, h = rng.uniform(1, 10, 2)
        P = ortho(-w, w * rng.uniform(0.2, 1), -h, h, near, far)
    else:
        P = frustum(-near, near * rng.uniform(0.5, 1.5), -near, near, near, far)
    vp = (float(rng.integers(0, 50)), float(rng.integers(0, 50)), float(rng.integers(64, 1200)),
          float(rng.integers(64, 900)))
    return M, P, vp, near, far
