"""course.grading.wire: values as data across the sandbox boundary, and nothing else."""

from __future__ import annotations

import base64
import collections
import json

import numpy as np
import pytest

from course import planar_chain, solve
from course.grading.wire import WireError, decode, dumps, encode, loads, parse
from course.kinematics.chain import Chain, Joint
from course.maths.transforms import trans3
from course.picking import Box, Capsule, Node, Ray, Sphere


def roundtrip(value):
    return loads(dumps(value))


def test_plain_values_keep_their_kind():
    value = [None, True, 3, -2**70, 1.5, float("inf"), complex(1, -2), "text", (1, (2.0,)), {"k": [1]},
             np.float32(2.5), np.int8(-3), np.bool_(True), np.arange(6, dtype=np.int16).reshape(2, 3),
             np.array([1 + 2j]), np.zeros((0, 3))]
    back = roundtrip(value)
    assert back[:10] == value[:10]
    assert type(back[8]) is tuple and type(back[8][1]) is tuple and type(back[9]) is dict
    for got, want in zip(back[10:], value[10:], strict=True):
        assert type(got) is type(want) and np.asarray(got).dtype == np.asarray(want).dtype
        assert np.array_equal(got, want)
    assert np.isnan(roundtrip(float("nan")))
    assert roundtrip(np.array([[1.0, 2.0]])).flags.writeable  # a fresh array, not a view of the message


def test_objects_cross_as_the_plain_data_they_hold():
    Pair = collections.namedtuple("Pair", "a b")
    assert type(roundtrip(Pair(1, 2))) is tuple

    class Rigged(np.ndarray):
        def __eq__(self, other):
            return True

    back = roundtrip(np.ones(2).view(Rigged))
    assert type(back) is np.ndarray and not np.array_equal(back, np.zeros(2))

    class Sneaky:
        def __array__(self, dtype=None, copy=None):
            return np.eye(3)

        def __float__(self):
            return 2.0

    for bad in (Sneaky(), lambda: 1, {1: "int key"}, np.array(["text"]), np.array([object()]), {1, 2}):
        with pytest.raises(WireError):
            encode(bad)


def test_package_objects_are_rebuilt_with_their_constructors():
    arm = planar_chain([1.0, 2.0], limits=[(0, 1), None])
    back = roundtrip(arm)
    assert isinstance(back, Chain) and np.allclose(back.limits, arm.limits)
    assert np.allclose(back.end_point([0.3, 0.4]), arm.end_point([0.3, 0.4]))
    mixed = Chain([Joint.revolute(1.0), Joint.prismatic(axis=(0.6, 0.8, 0.0), name="slide")], dim=2)
    assert roundtrip(mixed).names == mixed.names
    scene = Node("root", None, [Box([0, 0, 0], [1, 1, 1])],
                 [Node("arm", trans3(1, 0, 0), [Sphere([0, 0, 0], 0.5), Capsule([0, 0, 0], [1, 0, 0], 0.1)])])
    again = roundtrip(scene)
    assert again.children[0].name == "arm" and np.allclose(again.bounds, scene.bounds)
    assert np.allclose(roundtrip(Ray([0, 0, 1], [0, 0, 2])).direction, [0, 0, 2])
    result = solve(arm, [1.5, 1.0], [0.5, 0.5])
    back = roundtrip(result)
    assert type(back).__name__ == "IKResult" and len(back.history) == len(result.history)
    data = json.loads(dumps(arm))
    data["fields"]["dim"] = 4  # the constructor judges the data
    with pytest.raises(WireError, match="not a valid Chain: dim must be 2 or 3"):
        decode(data)


@pytest.mark.parametrize("data, words", [
    ({"t": "ndarray", "dtype": "<f8", "shape": [3], "data": "AAAA"}, "does not fit shape"),
    ({"t": "ndarray", "dtype": "|O", "shape": [1], "data": ""}, "dtype object"),
    ({"t": "ndarray", "dtype": "<U3", "shape": [1], "data": ""}, "only numbers"),
    ({"t": "ndarray", "dtype": "<f8", "shape": [-1], "data": ""}, "bad shape"),
    ({"t": "ndarray", "dtype": "<f8", "shape": [1], "data": "not base64!"}, "not base64"),
    ({"t": "scalar", "dtype": "<f8", "data": "AA=="}, "does not match"),
    ({"t": "object", "type": "course.grading.grader.Settings", "fields": {}}, "not a class of the package"),
    ({"t": "object", "type": "os.system", "fields": {}}, "not a class of the package"),
    ({"t": "object", "type": "course.kinematics.chain._Private", "fields": {}}, "not a class of the package"),
    ({"t": "object", "type": "course.picking.rays.Ray", "fields": {"origin": [0, 0, 0]}}, "needs exactly the fields"),
    ({"t": "callback", "id": 0}, "a function cannot cross in this direction"),
    ({"t": "tuple"}, "malformed"),
    ({"t": "pickle", "v": "gASVAAAA"}, "unknown kind"),
    ({"plain": "dict"}, "unknown kind"),
    ({"t": "int", "v": "9" * 5000}, "bad int"),
    ({"t": "float", "v": "1e999"}, "bad float"),
])
def test_malformed_data_is_refused(data, words):
    with pytest.raises(WireError, match=words):
        decode(data)


def test_limits_on_depth_size_and_json():
    deep = [1]
    for _ in range(40):
        deep = [deep]
    with pytest.raises(WireError, match="nested more than"):
        encode(deep)
    with pytest.raises(WireError, match="nested more than"):
        decode(json.loads(json.dumps(deep)))
    with pytest.raises(WireError, match="more than 100000 values"):
        decode(list(range(100_001)))
    with pytest.raises(WireError, match="MB of array data"):
        encode([np.zeros(5 * 2**20)] * 2)
    with pytest.raises(WireError, match="bare NaN"):
        parse(b"[NaN]")
    with pytest.raises(WireError, match="not valid JSON"):
        parse(b"[" * 100_000)
    with pytest.raises(WireError, match="not valid JSON"):
        parse(b"\xff\xfe")
    raw = base64.b64encode(np.ones(2).tobytes()).decode()
    assert decode({"t": "ndarray", "dtype": ">f8", "shape": [2], "data": raw}).dtype == np.dtype(">f8")


def test_functions_of_the_check_cross_as_callbacks_only_one_way():
    functions = []
    data = encode([lambda x: 2 * x, 3], callbacks=functions)
    assert data == [{"t": "callback", "id": 0}, 3] and len(functions) == 1
    made = decode(data, callback=lambda index: ("stub", index))
    assert made == [("stub", 0), 3]
    with pytest.raises(WireError, match="cannot cross in this direction"):
        decode(data)

    def proxy(*args):
        return None

    proxy.crosses_the_boundary = True
    with pytest.raises(WireError, match="proxy"):
        encode([proxy], callbacks=[])


def test_every_public_class_of_the_geometry_and_results_can_cross():
    """A module split (picking -> rays, scene, ...) must not silently stop its classes at the boundary."""
    import course
    from course.grading import wire

    # widgets and figures stay in the kernel that draws them: course.interactive (playgrounds, controllers,
    # views, the canvas) and course.plots never cross
    for name in course.__all__:
        obj = getattr(course, name)
        module = getattr(obj, "__module__", "")
        if isinstance(obj, type) and not module.startswith(("course.interactive.", "course.plots.")):
            assert module.removeprefix("course.") in wire.PACKAGE_MODULES, f"{name} lives in {module}"
