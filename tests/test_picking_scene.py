"""course.picking.scene: primitives in a hierarchy of nodes, bounding boxes, the nearest hit, chains as scenes."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from course.kinematics.chain import Chain, Joint, planar_chain
from course.maths.transforms import rot3, trans3
from course.picking.rays import Ray, intersect_box, intersect_capsule, intersect_sphere
from course.picking.scene import (
    Box,
    Capsule,
    Hit,
    Node,
    PickStats,
    Segment2D,
    Sphere,
    chain_scene,
    hit_link,
    pick,
    pick_brute_force,
    pick_descend,
)


# ---------------------------------------------------------------------- primitives
def test_primitive_methods_agree_with_functions():
    ray = Ray([0.3, -4, 0.2], [0, 1, 0.05])
    assert Sphere([0, 0, 0], 1).intersect(ray) == intersect_sphere(ray, [0, 0, 0], 1)
    assert Box([-1, -1, -1], [1, 1, 1]).intersect(ray) == intersect_box(ray, [-1, -1, -1], [1, 1, 1])
    assert Capsule([0, 0, 0], [0, 0, 1], 0.5).intersect(ray) == intersect_capsule(ray, [0, 0, 0], [0, 0, 1], 0.5)


# ----------------------------------------------------------------------- hierarchy
def _random_transform(rng, scale):
    T = trans3(*rng.uniform(-2, 2, 3)) @ rot3(rng.normal(size=3), rng.uniform(-np.pi, np.pi))
    if scale:
        T = T @ np.diag([*rng.uniform(0.5, 1.5, 3), 1.0])
    return T


def _random_primitive(rng):
    kind = rng.integers(4)
    if kind == 0:
        return Sphere(rng.uniform(-1, 1, 3), rng.uniform(0.05, 0.6))
    if kind == 1:
        lo = rng.uniform(-1, 1, 3)
        return Box(lo, lo + rng.uniform(0.05, 1, 3))
    if kind == 2:
        return Capsule(rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3), rng.uniform(0.05, 0.4))
    return Segment2D(rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2), rng.uniform(0.05, 0.3))


def random_scene(seed, n_nodes, scale=False, empty_fraction=0.3):
    rng = np.random.default_rng(seed)
    parent = [-1] + [int(rng.integers(0, i)) for i in range(1, n_nodes)]
    children = [[] for _ in range(n_nodes)]
    built = [None] * n_nodes
    for i in range(n_nodes - 1, -1, -1):
        prims = [] if rng.random() < empty_fraction else [_random_primitive(rng) for _ in range(rng.integers(1, 3))]
        built[i] = Node(f"n{i}", _random_transform(rng, scale), prims, list(reversed(children[i])))
        if parent[i] >= 0:
            children[parent[i]].append(built[i])
    return built[0], rng


def _world_points(root):
    return np.array([W[:3, 3] for _, W, _ in root.walk()])


def _assert_same_hit(h1, h2, tol=1e-9):
    assert (h1 is None) == (h2 is None)
    if h1 is None:
        return
    assert h1.t == pytest.approx(h2.t, rel=tol, abs=tol)
    np.testing.assert_allclose(h1.point, h2.point, atol=1e-8)
    if h1.path != h2.path:  # only a tie may pick another object
        assert abs(h1.t - h2.t) <= 1e-9


@settings(deadline=None, max_examples=60)
@given(seed=st.integers(0, 2**32 - 1), n_nodes=st.integers(1, 40), scale=st.booleans())
def test_hierarchical_pick_equals_brute_force(seed, n_nodes, scale):
    root, rng = random_scene(seed, n_nodes, scale)
    targets = _world_points(root)
    for k in range(8):
        if k % 4 == 3:  # some rays anywhere, most aimed at a node
            origin, direction = rng.normal(size=3) * 8, rng.normal(size=3)
        else:
            origin = rng.normal(size=3)
            origin = 10 * origin / np.linalg.norm(origin)
            direction = targets[rng.integers(len(targets))] + rng.normal(size=3) * 0.3 - origin
        ray = Ray(origin, direction)
        s_fast, s_brute, s_desc, s_desc_brute = PickStats(), PickStats(), PickStats(), PickStats()
        fast = pick(root, ray, stats=s_fast)
        brute = pick_brute_force(root, ray, stats=s_brute)
        desc = pick_descend(root, ray, stats=s_desc)
        desc_brute = pick_descend(root, ray, use_bounds=False, stats=s_desc_brute)
        _assert_same_hit(fast, brute, tol=0)
        if fast is not None:
            assert fast.path == brute.path
        _assert_same_hit(fast, desc)
        _assert_same_hit(fast, desc_brute)
        # the fast version makes (and counts) exactly the tests of the readable descent
        assert s_fast == s_desc
        assert s_brute.primitive_tests == s_desc_brute.primitive_tests == sum(len(n.primitives) for _, _, n in root.walk())
        assert s_brute.box_tests == 0
        assert s_fast.primitive_tests <= s_brute.primitive_tests
        if fast is not None:  # the hit point is on the reported primitive, in its node's coordinates
            prim = fast.node.primitives[fast.primitive]
            local_ray = ray.to_local(dict((p, W) for p, W, _ in root.walk())[fast.path])
            assert prim.intersect(local_ray) == pytest.approx(fast.t, rel=1e-9, abs=1e-9)


def test_bounding_boxes_save_primitive_tests():
    # a grid of 100 separate little arms: a ray hitting one arm tests few primitives
    arms = [Node(f"arm{i}", trans3(3 * (i % 10), 3 * (i // 10), 0),
                 [Capsule([0, 0, 0], [1, 0, 0], 0.2)],
                 [Node(f"hand{i}", trans3(1, 0, 0), [Sphere([0, 0, 0], 0.3), Box([0, 0, 0], [0.1, 0.1, 0.1])])])
            for i in range(100)]
    root = Node("world", None, [], arms)
    ray = Ray([3 * 4 + 0.5, 3 * 7, 10], [0, 0, -1])  # onto arm 74
    s_bounds, s_brute = PickStats(), {}
    hit = pick(root, ray, stats=s_bounds)
    brute = pick(root, ray, use_bounds=False, stats=s_brute)
    assert hit.path == brute.path == ("world", "arm74")
    assert hit.t == pytest.approx(10 - 0.2)
    assert s_brute == {"box_tests": 0, "primitive_tests": 300}
    assert s_bounds.primitive_tests <= 3 < 300
    assert s_bounds.box_tests < 110


def test_nearest_of_overlapping_objects_whatever_the_order():
    ray = Ray([0, 0, 10], [0, 0, -1])
    a = Node("a", None, [Sphere([0, 0, 0], 2)])  # front at z = 2
    b = Node("b", trans3(0, 0, 1), [Sphere([0, 0, 0], 1.5)])  # front at z = 2.5 (nearest)
    c = Node("c", None, [Box([-1, -1, -1], [1, 1, 1])], [Node("c1", trans3(0, 0, 0.5), [Capsule([0, 0, 0], [0, 0, 1.5], 0.5)])])
    # c1: capsule top at z = 0.5 + 1.5 + 0.5 = 2.5... put it slightly higher to be the nearest
    d = Node("d", trans3(0, 0, 0.6), [Capsule([0, 0, 0], [0, 0, 1.5], 0.5)])  # top at z = 2.6
    for order in ([a, b, c, d], [d, c, b, a], [b, d, a, c]):
        root = Node("root", None, [], order)
        hit = pick(root, ray)
        assert hit.path == ("root", "d")
        assert hit.t == pytest.approx(10 - 2.6)
        np.testing.assert_allclose(hit.point, [0, 0, 2.6], atol=1e-12)
        np.testing.assert_allclose(hit.local_point, [0, 0, 2.0], atol=1e-12)
    # nested: the nearest is a grandchild
    deep = Node("root", None, [Sphere([0, 0, 0], 1)], [Node("k", trans3(0, 0, 1), [], [Node("g", trans3(0, 0, 1), [Sphere([0, 0, 0], 0.5)])])])
    assert pick(deep, ray).path == ("root", "k", "g")
    assert pick(deep, ray).t == pytest.approx(7.5)


def test_a_miss_returns_none_and_tests_no_primitive():
    root, _ = random_scene(7, 30)
    stats = PickStats()
    far_away = Ray([1000, 1000, 1000], [1, 0, 0])
    assert pick(root, far_away, stats=stats) is None
    assert stats == PickStats(box_tests=1, primitive_tests=0)
    assert pick_brute_force(root, far_away) is None
    assert pick(Node("empty"), Ray([0, 0, 0], [1, 0, 0])) is None


def test_node_validation_and_2d_transforms():
    with pytest.raises(TypeError, match="primitives\\[0\\]"):
        Node("n", None, ["sphere"])
    with pytest.raises(TypeError, match="children\\[0\\]"):
        Node("n", None, [], [1])
    with pytest.raises(ValueError, match="last row"):
        Node("n", np.ones((4, 4)))
    with pytest.raises(ValueError, match="invertible"):
        Node("n", np.diag([1.0, 0.0, 1.0, 1.0]))
    T2 = np.array([[0, -1, 2], [1, 0, 0], [0, 0, 1.0]])  # 2D: rotate 90 degrees, then x += 2
    n = Node("n", T2, [Sphere([1, 0], 0.1)])
    hit = pick(Node("root", None, [], [n]), Ray([2, 1, 5], [0, 0, -1]))
    assert hit.path == ("root", "n") and hit.t == pytest.approx(4.9)


def test_deep_chains_need_no_recursion():
    chain = planar_chain(np.full(3000, 0.01))
    q = np.full(3000, 2 * np.pi / 3000)
    scene = chain_scene(chain, q, 0.002)
    P = chain.joint_positions(q)
    target = chain.point_on_link(q, 2000, 0.5)
    hit = pick(scene, Ray([*target, 1], [0, 0, -1]))
    assert hit.path[-1] == 2000 and len(hit.path) == 2002
    assert hit_link(hit) == (2000, pytest.approx(0.5, abs=1e-6))
    assert scene.bounds[0][0] == pytest.approx(P[:, 0].min() - 0.002, abs=1e-6)


# --------------------------------------------------------------------- chain scenes
def test_chain_scene_2d_hits_the_link_under_the_point():
    chain = planar_chain([1.0, 0.8, 0.5])
    q = np.array([0.3, -0.9, 1.2])
    scene = chain_scene(chain, q, 0.05)
    for i in range(3):
        for s in (0.2, 0.5, 0.9):
            p = chain.point_on_link(q, i, s)
            hit = pick(scene, Ray([*p, 3], [0, 0, -1]))
            assert hit.path == ("chain", *range(i + 1))
            link, frac = hit_link(hit)
            assert link == i and frac == pytest.approx(s, abs=1e-9)
            assert hit.t == pytest.approx(3 - 0.05)
    assert pick(scene, Ray([5, 5, 3], [0, 0, -1])) is None


def test_chain_scene_3d_and_nearest_link_where_links_overlap():
    joints = [Joint.revolute(1.0, axis=(0, 0, 1)), Joint.revolute(1.0, axis=(0, 1, 0)), Joint.revolute(1.0, axis=(0, 0, 1))]
    chain = Chain(joints, dim=3)
    q = np.array([0.4, -0.7, 0.9])
    scene = chain_scene(chain, q, 0.1)
    P = chain.joint_positions(q)
    for i in range(3):
        p = chain.point_on_link(q, i, 0.5)
        axis = P[i + 1] - P[i]
        side = np.cross(axis, [0.3, 0.2, 1.0])
        side /= np.linalg.norm(side)
        hit = pick(scene, Ray(p + 5 * side, -side))
        assert hit.path[-1] == i
        assert hit.t == pytest.approx(4.9, abs=1e-9)
        assert hit_link(hit) == (i, pytest.approx(0.5, abs=1e-9))
    # folded arm (joints about y): seen from above, the link on top is the one picked
    folded = Chain([Joint.revolute(1.0, axis=(0, 1, 0)), Joint.revolute(1.0, axis=(0, 1, 0))], dim=3)
    for q1, on_top in ((-(np.pi - 0.2), 1), (np.pi - 0.2, 0)):  # link 1 folds back above / below link 0
        scene_f = chain_scene(folded, [0.0, q1], 0.05)
        assert (folded.joint_positions([0.0, q1])[2][2] > 0) == (on_top == 1)
        hit = pick(scene_f, Ray([0.5, 0, 10], [0, 0, -1]))
        assert hit.path[-1] == on_top
        assert pick_brute_force(scene_f, Ray([0.5, 0, 10], [0, 0, -1])).path == hit.path


def test_chain_scene_rejects_negative_radius():
    with pytest.raises(ValueError, match="radius must be >= 0"):
        chain_scene(planar_chain([1]), [0], -0.1)


def test_hit_link_needs_a_chain_hit():
    hit = pick(Node("n", None, [Sphere([0, 0, 0], 1)]), Ray([0, 0, 5], [0, 0, -1]))
    assert isinstance(hit, Hit)
    with pytest.raises(ValueError, match="chain_scene"):
        hit_link(hit)


# --------------------------------------------------------------------- bad input
def test_bad_input_messages():
    for make in (lambda: Sphere([0, 0, 0], -1), lambda: Capsule([0, 0, 0], [1, 0, 0], -0.5)):
        with pytest.raises(ValueError, match="radius must be >= 0"):
            make()
    with pytest.raises(ValueError, match="lo must be <= hi"):
        Box([1, 0, 0], [0, 1, 1])
    with pytest.raises(ValueError, match="a and b must lie in the plane z = 0"):
        Segment2D([0, 0, 1], [1, 0, 0], 0.1)
    with pytest.raises(TypeError, match="stats must be"):
        pick(Node("n", None, [Sphere([0, 0, 0], 1)]), Ray([0, 0, 5], [0, 0, -1]), stats=[])
    with pytest.raises(TypeError, match="root must be a Node"):
        pick("scene", Ray([0, 0, 5], [0, 0, -1]))


# ------------------------------------------------------ huge and tiny finite inputs
BOUND = "must have entries of magnitude <= 1e\\+150 \\(larger ones overflow squared distances\\)"


@pytest.mark.parametrize("call, match", [
    (lambda: Sphere([1e200, 0, 0], 1), "center " + BOUND),
    (lambda: Sphere([0, 0, 0], 1e154), r"radius must be <= 1e\+150"),
    (lambda: Box([-1e300] * 3, [0, 0, 0]), "lo " + BOUND),
    (lambda: Capsule([0, 0, 0], [1e308, 0, 0], 1), "b " + BOUND),
    (lambda: Segment2D([0, 0], [1, 0], 1e200), r"tolerance must be <= 1e\+150"),
    (lambda: Node("n", np.diag([1e200, 1, 1, 1])), "transform " + BOUND),
    (lambda: chain_scene(planar_chain([1e154, 1]), [0, 0], 0.1), "the chain's joint positions at q " + BOUND),
    (lambda: pick(Node("n", np.diag([1e-200, 1e-200, 1e-200, 1]), [Sphere([0, 0, 0], 1)]), Ray([0, 0, 5], [0, 0, -1])),
     r"the ray in the coordinates of node \('n',\) is out of range"),
    (lambda: pick_descend(Node("r", None, [], [Node("k", np.diag([1e-160, 1e-160, 1e-160, 1]), [Sphere([0, 0, 0], 1)])]),
                          Ray([0, 0, 5], [0, 0, -1])), r"the ray in the coordinates of node \('r', 'k'\) is out of range"),
    (lambda: pick(Node("a", np.diag([1e150, 1e150, 1e150, 1]), [], [Node("b", np.diag([1e150, 1e150, 1e150, 1]), [],
                                                                           [Node("c", np.diag([1e150, 1e150, 1e150, 1]),
                                                                                 [Sphere([0, 0, 0], 1)])])]),
                  Ray([0, 0, 5], [0, 0, -1])), "the scene's transforms compose to values too large for float64"),
])
def test_scenes_beyond_the_bound_are_a_clear_error(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_scenes_of_large_and_small_scale_pick_exactly():
    for s in (1e-100, 1e100):
        scene = Node("world", np.diag([s, s, s, 1.0]), [], [Node("ball", trans3(0, 0, 1), [Sphere([0, 0, 0], 0.5)])])
        ray = Ray([0, 0, 5 * s], [0, 0, -1])
        for hit in (pick(scene, ray), pick_descend(scene, ray), pick_brute_force(scene, ray)):
            assert hit.path == ("world", "ball")
            assert hit.t == pytest.approx(3.5 * s)
            np.testing.assert_allclose(hit.local_point, [0, 0, 0.5], atol=1e-12)
