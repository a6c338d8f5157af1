"""course.picking.selection, the GL_SELECT emulation: name stack, hit records, depths, pick region."""

import numpy as np
import pytest

from course.kinematics.chain import planar_chain
from course.maths.transforms import trans3
from course.picking.camera import look_at, ortho, perspective, pick_matrix, project
from course.picking.rays import ray_through_pixel
from course.picking.scene import Node, Sphere, chain_scene, pick
from course.picking.selection import DEPTH_MAX, MAX_RESOLUTION, HitRecord, SelectMode, select

VP = (0, 0, 200, 200)
EYE = look_at([0, 0, 5], [0, 0, 0], [0, 1, 0])
PERSP = perspective(60, 1, 1, 20)


def _lecture(x, y, d=5):
    """glGetIntegerv(GL_VIEWPORT); gluPickMatrix(x, y, 5, 5, viewport); gluPerspective(...); glRenderMode(GL_SELECT)"""
    return SelectMode(EYE, pick_matrix(x, y, d, d, VP) @ PERSP, VP)


def test_replay_of_the_lecture_code_names_and_depth_order():
    gl = _lecture(100, 100)  # the centre of the window
    gl.init_names()
    gl.push_name(0)
    gl.load_name(1)
    gl.draw_sphere([0, 0, 0], 1)  # under the cursor, front at z = 1
    gl.load_name(2)
    gl.draw_sphere([3, 0, 0], 0.5)  # off to the side: no hit
    gl.load_name(3)
    gl.draw_sphere([0, 0, -3], 1)  # under the cursor, behind sphere 1
    records = gl.end()  # numHits = glRenderMode(GL_RENDER)
    assert [r.names for r in records] == [(1,), (3,)]  # drawing order, only what is in the region
    r1, r3 = records
    assert r1.zmin < r3.zmin and r1.zmax < r3.zmax
    assert all(0 <= r.zmin <= r.zmax <= DEPTH_MAX and isinstance(r.zmin, int) for r in records)
    # depths are window depths scaled to 32 bits: the sphere's front and back poles
    assert r1.depth_min == pytest.approx(project([0, 0, 1], EYE, PERSP, VP)[2], abs=1e-9)
    assert r1.depth_max == pytest.approx(project([0, 0, -1], EYE, PERSP, VP)[2], abs=1e-9)
    assert r1.zmin == round(r1.depth_min * DEPTH_MAX)
    # the select buffer as OpenGL lays it out: count, zmin, zmax, names...
    assert gl.buffer == [1, r1.zmin, r1.zmax, 1, 1, r3.zmin, r3.zmax, 3]


def test_nothing_in_the_region_gives_no_record():
    gl = _lecture(10, 190)  # top-left corner: nothing there
    gl.init_names()
    gl.push_name(0)
    gl.load_name(1)
    gl.draw_sphere([0, 0, 0], 1)
    gl.draw_box([-1, -1, -1], [1, 1, 1])
    assert gl.end() == []
    assert gl.buffer == []


def test_opengl_name_stack_rules():
    gl = _lecture(100, 100)
    gl.init_names()
    with pytest.raises(ValueError, match="load_name on an empty name stack"):
        gl.load_name(1)  # the lecture's glInitNames(); glLoadName(1) needs a glPushName first
    with pytest.raises(ValueError, match="pop_name on an empty name stack"):
        gl.pop_name()
    gl.push_name(7)
    gl.push_name(8)
    gl.draw_sphere([0, 0, 0], 1)  # hit with names (7, 8)
    gl.pop_name()  # writes the record before popping
    gl.draw_sphere([0, 0, -2], 0.5)  # hit with names (7,)
    records = gl.end()
    assert [r.names for r in records] == [(7, 8), (7,)]
    with pytest.raises(ValueError, match="has ended"):
        gl.push_name(1)


def test_hits_without_names_and_repeated_names():
    gl = _lecture(100, 100)
    gl.draw_sphere([0, 0, 0], 1)  # before any name: a record with no names
    gl.init_names()
    gl.push_name(5)
    gl.draw_sphere([0, 0, 0], 1)
    gl.draw_sphere([0, 0, -4], 1)  # same name: one record, the depth range widens
    records = gl.end()
    assert [r.names for r in records] == [(), (5,)]
    assert records[1].depth_max == pytest.approx(project([0, 0, -5], EYE, PERSP, VP)[2], abs=1e-9)


def test_lines_and_triangles_are_clipped_like_opengl():
    gl = _lecture(100, 100, d=4)
    gl.init_names()
    gl.push_name(1)
    gl.draw_lines([[[-3, 0, 0], [3, 0, 0]]])  # crosses the region, both ends outside: a hit
    gl.load_name(2)
    gl.draw_lines([[[-3, 1, 0], [3, 1, 0]]])  # passes above the region: no hit
    gl.load_name(3)
    gl.draw_triangles([[[-5, -5, 0], [5, -5, 0], [0, 5, 0]]])  # covers the region, vertices all outside: a hit
    gl.load_name(4)
    gl.draw_triangles([[[1, 1, 0], [2, 1, 0], [1, 2, 0]]])  # elsewhere
    gl.load_name(5)
    gl.draw_points([[0, 0, 0.5], [2, 2, 0]])  # one point inside
    gl.load_name(6)
    gl.draw_points([[0, 0, 30]])  # behind the eye: clipped
    records = gl.end()
    assert [r.names for r in records] == [(1,), (3,), (5,)]
    z_plane = project([0, 0, 0], EYE, PERSP, VP)[2]
    assert records[1].depth_min == pytest.approx(z_plane, abs=1e-9)
    assert records[1].depth_max == pytest.approx(z_plane, abs=1e-9)
    assert records[2].depth_min == pytest.approx(project([0, 0, 0.5], EYE, PERSP, VP)[2], abs=1e-9)  # 32-bit depth steps


def test_select_on_a_scene_uses_the_node_paths():
    a = Node("a", None, [Sphere([0, 0, 0], 1)])
    b = Node("b", trans3(0, 0, -3), [Sphere([0, 0, 0], 1)], [Node("c", trans3(3, 0, 0), [Sphere([0, 0, 0], 0.5)])])
    scene = Node("scene", None, [], [b, a])
    records = select(scene, 100, 100, 5, 5, EYE, PERSP, VP)
    assert [r.names for r in records] == [("scene", "b"), ("scene", "a")]  # drawing order, not depth order
    nearest = min(records, key=lambda r: r.zmin)
    assert nearest.names == ("scene", "a")
    assert nearest.names == pick(scene, ray_through_pixel(100, 100, EYE, PERSP, VP)).path
    # c, off to the side, is found where it is drawn
    px = project([3, 0, -3], EYE, PERSP, VP)
    assert [r.names for r in select(scene, px[0], px[1], 3, 3, EYE, PERSP, VP)] == [("scene", "b", "c")]
    # and nothing in an empty corner
    assert select(scene, 2, 2, 3, 3, EYE, PERSP, VP) == []


def test_select_agrees_with_pick_on_a_chain():
    chain = planar_chain([1.0, 1.0, 0.8])
    q = np.array([0.4, 0.9, -1.3])
    scene = chain_scene(chain, q, 0.08)
    P = ortho(-3, 3, -3, 3, -5, 5)
    M = np.eye(4)
    for i in range(chain.n):
        p = chain.point_on_link(q, i, 0.5)
        px = project([*p, 0], M, P, VP)
        records = select(scene, px[0], px[1], 2, 2, M, P, VP)
        assert [r.names for r in records] == [("chain", *range(i + 1))]
        assert pick(scene, ray_through_pixel(px[0], px[1], M, P, VP)).path == records[0].names


def test_hit_record_buffer_and_validation():
    assert HitRecord(("a",), 0, 10).buffer() == [1, 0, 10, "a"]
    with pytest.raises(ValueError, match="viewport"):
        SelectMode(np.eye(4), np.eye(4), (0, 0, 0, 10))
    with pytest.raises(TypeError, match="primitive must be"):
        SelectMode(np.eye(4), np.eye(4), VP).draw("sphere")
    with pytest.raises(ValueError, match="radius must be >= 0"):
        SelectMode(np.eye(4), np.eye(4), VP).draw_sphere([0, 0, 0], -1)
    with pytest.raises(TypeError, match="root must be a Node"):
        select("scene", 1, 1, 5, 5, EYE, PERSP, VP)


@pytest.mark.parametrize("resolution", [3, -3, 2.5, MAX_RESOLUTION + 1, 10**9, 1e300])
def test_mesh_resolution_is_checked_before_any_mesh_is_made(resolution):
    # a huge resolution used to build a mesh of resolution**2 triangles (10**9: out of memory)
    with pytest.raises(ValueError, match=rf"resolution must be an integer in \[4, {MAX_RESOLUTION}\] "
                                         r"\(segments around a sphere\), got "):
        select(Node("n", None, [Sphere([0, 0, 0], 1)]), 100, 100, 5, 5, EYE, PERSP, VP, resolution=resolution)


def test_drawing_checks_shapes_and_overflow_with_messages():
    gl = SelectMode(EYE, PERSP, VP)
    with pytest.raises(ValueError, match=r"segments must have shape \(N, 2, 3\), got shape \(4,\)"):
        gl.draw_lines([0, 0, 0, 1])
    with pytest.raises(ValueError, match=r"triangles must have shape \(N, 3, 3\), got shape \(2, 2\)"):
        gl.draw_triangles([[0, 0], [1, 1]])
    with pytest.raises(ValueError, match=r"the clip coordinates of points .* overflows float64"):
        gl.draw_points([[1e308, 1e308, 1e308]], transform=np.diag([1e150, 1e150, 1e150, 1.0]))
    gl.draw_points([0, 0, 0, 0, 0, 1])  # a flat list of points is fine, as glVertex3f calls are
    assert [r.names for r in gl.end()] == [()]
