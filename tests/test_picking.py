"""course.picking, the facade: every name it had still imports, the modules behind it depend one way,
the exercises' forbidden paths still resolve and still trip, and malformed input is an error with a message."""

import ast
import json
import re
import warnings
from pathlib import Path

import numpy as np
import pytest

import course
import course.picking as picking
from course._validate import as_finite, as_scalar

ROOT = Path(__file__).resolve().parents[1]

#: course.picking's public names before it was split into modules (its __all__ then): all must keep working.
NAMES_BEFORE_THE_SPLIT = (
    "perspective", "frustum", "ortho", "look_at", "project", "unproject", "pick_matrix", "window_from_top_left",
    "check_viewport", "Ray", "ray_through_pixel", "eye_position", "intersect_sphere", "intersect_box",
    "intersect_capsule", "intersect_segment_2d", "Sphere", "Box", "Capsule", "Segment2D", "Node", "Hit", "PickStats",
    "pick", "pick_brute_force", "pick_descend", "chain_scene", "hit_link", "SelectMode", "HitRecord", "select",
    "DEPTH_MAX", "pick_2d", "closest_on_segments", "data_from_pixel", "pixels_to_data", "pick_2d_on_axes",
    "axes2d_camera", "axes3d_camera", "ray_from_axes3d", "drag_in_screen_plane",
)
#: The modules course.picking gathers, each after the ones it may import (the dependency order).
LAYERS = ("maths.geometry", "picking.camera", "picking.rays", "picking.scene", "picking.picking2d", "picking.selection",
          "picking.dragging", "picking")


def test_every_name_of_the_old_module_is_still_importable_and_is_the_real_thing():
    assert set(picking.__all__) == set(NAMES_BEFORE_THE_SPLIT)
    for name in NAMES_BEFORE_THE_SPLIT:
        obj = getattr(picking, name)
        home = getattr(obj, "__module__", None)
        if home is not None and home.startswith("course."):  # a class or function: picking re-exports its home's
            assert getattr(__import__(home, fromlist=[name]), name) is obj, name
            assert home != "course.picking", f"{name} should live in a module named for what it holds"


def test_contract_names_are_re_exported_from_course_through_the_lazy_map():
    for name in ("perspective", "ortho", "look_at", "project", "unproject", "pick_matrix", "Ray", "ray_through_pixel",
                 "intersect_sphere", "intersect_box", "intersect_capsule", "Node", "pick", "Hit", "select", "HitRecord",
                 "chain_scene", "pick_2d", "drag_in_screen_plane"):
        assert getattr(course, name) is getattr(picking, name), name
    for name, module in course._LAZY.items():
        if module in LAYERS:  # the map names the module that defines the object, so no import goes round
            assert getattr(course, name).__module__ == f"course.{module}", name


def _forbidden_paths():
    paths = set()
    for nb in [*ROOT.glob("solutions/*.ipynb"), *ROOT.glob("exercises/*.ipynb")]:
        for cell in json.loads(nb.read_text())["cells"]:
            for block in re.findall(r"forbid(?:=|_also\()\[([^\]]*)\]", "".join(cell["source"])):
                paths.update(re.findall(r'"(course\.(?:picking|camera)\.[\w.]+)"', block))
    return sorted(paths)


def test_the_exercises_forbidden_paths_still_resolve():
    from course.exercises.forbid import _resolve

    paths = _forbidden_paths()
    assert "course.picking.unproject" in paths and "course.picking.Node.bounds" in paths  # 10-selection's
    for path in paths:  # a path that no longer resolves would forbid nothing, silently
        owner, name, obj = _resolve(path)
        assert callable(obj) or isinstance(obj, property), path


def test_a_student_unproject_built_on_the_package_is_still_caught():
    # ray_through_pixel and drag_in_screen_plane run course.picking.camera.unproject's code, which the run-time
    # record of the self-check and of the grader (course.exercises.callwatch) recognises, however it is reached
    from course.exercises import Question, expect_close

    def via_ray(win, modelview, projection, viewport):
        ray = picking.ray_through_pixel(win[0], win[1], modelview, projection, viewport)
        return ray.origin

    def via_drag(win, modelview, projection, viewport):
        anchor = picking.ray_through_pixel(win[0], win[1], modelview, projection, viewport).origin
        return picking.drag_in_screen_plane(anchor, win[:2], win[:2], modelview, projection, viewport)

    for answer in (via_ray, via_drag):
        q = Question("unproject", points=1, answer="unproject", namespace={"unproject": answer},
                     forbid=["course.picking.camera.unproject", "course.picking.unproject", "course.unproject",
                             "course.picking.camera._inverse_of"])

        @q.part(1, "a literal case")
        def _(unproject):
            expect_close(unproject(np.array([75.0, 75.0, 0.0]), np.eye(4), picking.ortho(-2, 2, -2, 2),
                                   (0, 0, 100, 100)), [1, 1, 1], "unproject")

        r = q.run()
        assert (r.points, r.status) == (0, "forbidden"), answer.__name__
        assert "course.picking.camera.unproject" in r.message


def _imports(module):
    """The course modules ``module`` imports at the top level (not inside functions), and whether it imports matplotlib."""
    path = ROOT / "course" / module.replace(".", "/")
    tree = ast.parse((path / "__init__.py" if path.is_dir() else path.with_suffix(".py")).read_text())
    names, mpl = set(), False
    for node in tree.body:
        if isinstance(node, ast.ImportFrom):
            if (node.module or "").startswith("course."):
                base = node.module.removeprefix("course.")
                for a in node.names:  # ``from course.picking import camera`` imports the module picking.camera
                    sub = ROOT / "course" / base.replace(".", "/") / f"{a.name}.py"
                    names.add(f"{base}.{a.name}" if sub.is_file() else base)
            mpl |= (node.module or "").startswith("matplotlib")
        elif isinstance(node, ast.Import):
            mpl |= any(a.name.startswith("matplotlib") for a in node.names)
    return names, mpl


def test_dependencies_point_one_way_and_no_matplotlib():
    for k, module in enumerate(LAYERS):
        imported, mpl = _imports(module)
        later = imported & set(LAYERS[k:])
        assert not later, f"course.{module} imports {sorted(later)}, which come after it: a cycle in the making"
        assert not mpl, f"course.{module} imports matplotlib (only plotting and widgets may)"
        assert not {m for m in imported if m.split(".")[0] in {"plots", "interactive"} or m == "kinematics.solvers"}, \
            module


# ------------------------------------------------------------------------------ complex input
# course._validate rejects complex arrays (from the "solvers" work); every picking entry point converts through it.
# Python complex numbers in lists already fail (float() refuses them); numpy complex arrays and scalars are the test.
def _validate_rejects_complex():
    for convert in (lambda: as_finite(np.array([1 + 1j]), "x"), lambda: as_scalar(np.complex128(1), "x")):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # numpy's ComplexWarning when it drops the imaginary part
                convert()
        except TypeError:
            continue
        return False
    return True


M, P, VP = picking.look_at([0, 0, 5], [0, 0, 0], [0, 1, 0]), picking.perspective(60, 1, 1, 10), (0, 0, 100, 100)
RAY = picking.Ray([0, 0, 5], [0, 0, -1])
SCENE = picking.Node("n", None, [picking.Sphere([0, 0, 0], 1)])
COMPLEX_CALLS = {
    "perspective near": lambda: picking.perspective(60, 1, np.complex128(1), 10),
    "ortho": lambda: picking.ortho(np.complex128(-1), 1, -1, 1),
    "look_at eye": lambda: picking.look_at(np.array([0, 0, 5 + 1j]), [0, 0, 0], [0, 1, 0]),
    "project obj": lambda: picking.project(np.array([1j, 0, 0]), M, P, VP),
    "project modelview": lambda: picking.project([0, 0, 0], M + 0j, P, VP),
    "unproject win": lambda: picking.unproject(np.array([50, 50, 0.5j]), M, P, VP),
    "pick_matrix viewport": lambda: picking.pick_matrix(50, 50, 5, 5, np.array(VP) + 0j),
    "window_from_top_left": lambda: picking.window_from_top_left(np.complex128(1), 2, 100),
    "eye_position": lambda: picking.eye_position(M + 1j),
    "Ray origin": lambda: picking.Ray(np.array([0, 0, 5j]), [0, 0, -1]),
    "ray_through_pixel": lambda: picking.ray_through_pixel(np.complex128(50), 50, M, P, VP),
    "intersect_sphere radius": lambda: picking.intersect_sphere(RAY, [0, 0, 0], np.complex128(1)),
    "intersect_capsule a": lambda: picking.intersect_capsule(RAY, np.array([0, 0, 1j]), [1, 0, 0], 0.5),
    "Box lo": lambda: picking.Box(np.zeros(3) + 0j, [1, 1, 1]),
    "Node transform": lambda: picking.Node("n", np.eye(4) + 0j),
    "chain_scene q": lambda: picking.chain_scene(course.planar_chain([1, 1]), np.array([0j, 0]), 0.1),
    "pick_2d xy": lambda: picking.pick_2d([[0, 0]], np.array([0, 1j]), 1),
    "closest_on_segments": lambda: picking.closest_on_segments(np.zeros((1, 2, 2)) + 0j, [0, 0]),
    "select modelview": lambda: picking.select(SCENE, 50, 50, 5, 5, M + 0j, P, VP),
    "SelectMode resolution": lambda: picking.SelectMode(M, P, VP, resolution=np.complex128(16)),
    "drag_in_screen_plane": lambda: picking.drag_in_screen_plane([0, 0, 0], [0, 0], np.array([1j, 0]), M, P, VP),
    "Joint axis": lambda: course.Joint.revolute(1, axis=np.array([0, 0, 1 + 0j])),
    "Joint length": lambda: course.Joint.revolute(np.complex128(1)),
}


@pytest.mark.xfail(not _validate_rejects_complex(), strict=True,
                   reason="course._validate does not reject complex arrays yet (the solvers branch adds it)")
@pytest.mark.parametrize("what", sorted(COMPLEX_CALLS))
def test_complex_input_is_a_type_error(what):
    with pytest.raises(TypeError, match="complex|must be a number|array of numbers|real"):
        COMPLEX_CALLS[what]()


def test_complex_limits_are_a_type_error():  # Joint limits may be infinite, so they are checked in course.kinematics.chain
    with pytest.raises(TypeError, match=r"limits must be real numbers \(lo, hi\), got complex values"):
        course.Joint.revolute(1, limits=np.array([0, 1 + 1j]))
