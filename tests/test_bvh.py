"""BVH files: parse(format(h, m)) gives back h and m bit for bit and format(parse(format)) the same text (a
hand-written skeleton and random ones), forward kinematics by hand and against explicit matrix products,
every order of the rotation channels, the line named by each malformed input, and the checks of the writers."""

import itertools
import os
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from course.kinematics.bvh import (
    CHANNEL_NAMES,
    BvhError,
    BvhHierarchy,
    BvhJoint,
    end_site_positions,
    format_bvh,
    joint_frames,
    joint_positions,
    local_rotation,
    parse_bvh,
    read_bvh,
    write_bvh,
)

FEW = settings(max_examples=40, deadline=None)
POS = ("Xposition", "Yposition", "Zposition")
ZXY = ("Zrotation", "Xrotation", "Yrotation")
ROOT6 = POS + ZXY

#: A root with 6 channels, joints of every kind: 3 rotations in three orders, no channels, 6 channels
#: with the positions among the rotations; three End Sites, one under a joint that also has children.
SKELETON = BvhHierarchy((
    BvhJoint("Hips", None, (0.0, 0.0, 0.0), ROOT6),
    BvhJoint("Spine", 0, (0.0, 1.5, 0.0), ("Zrotation", "Yrotation", "Xrotation")),
    BvhJoint("Neck", 1, (0.0, 0.5, 0.0), ()),
    BvhJoint("Head", 2, (0.0, 0.25, 0.125), ("Xrotation", "Yrotation", "Zrotation"), end_site=(0.0, 0.3, 0.0)),
    BvhJoint("LeftArm", 1, (0.5, 0.25, -0.0), ("Yrotation", "Xrotation", "Zrotation"), end_site=(0.1, 0.0, 0.0)),
    BvhJoint("LeftHand", 4, (1.0, 0.0, 0.0), ZXY, end_site=(0.25, 0.0, 0.0)),
    BvhJoint("RightLeg", 0, (-0.5, -1.0, 0.0),
             ("Zrotation", "Xposition", "Xrotation", "Yposition", "Yrotation", "Zposition"), end_site=(0, -1, 0)),
), frame_time=1 / 30)

#: SKELETON as a person might type it: CRLF, tabs and spaces, blank lines, braces on the statement's line.
MESSY = "\ufeff" + "\r\n".join([
    "HIERARCHY",
    "ROOT   Hips {",
    "  OFFSET 0 0 0",
    "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",
    "",
    "  JOINT Spine",
    "  {  OFFSET 0.0 1.5 0.0",
    "     CHANNELS 3 Zrotation Yrotation Xrotation",
    "     JOINT Neck { OFFSET 0 .5 0 }",
    "  }",
    "}",
])
MESSY_SPINE = MESSY.replace("     JOINT Neck { OFFSET 0 .5 0 }", "\r\n".join([
    "     JOINT Neck { OFFSET 0 .5 0 CHANNELS 0",
    "\t\tJOINT Head { OFFSET 0 0.25 1.25e-1 CHANNELS 3 Xrotation Yrotation Zrotation",
    "\t\t\tEnd Site { OFFSET 0 +0.3 0 } } }",
    "     JOINT LeftArm { OFFSET 0.5 0.25 -0.0",
    "       CHANNELS 3 Yrotation Xrotation Zrotation",
    "       JOINT LeftHand { OFFSET 1 0 0",
    "         CHANNELS 3 Zrotation Xrotation Yrotation",
    "         End Site { OFFSET 0.25 0 0 } }",
    "       End  Site",
    "       {",
    "         OFFSET 0.1 0 0",
    "       }",
    "     }",
]))
MESSY_TEXT = MESSY_SPINE.replace("  }\r\n}", "\r\n".join([
    "  }",
    "  JOINT RightLeg { OFFSET -0.5 -1 0",
    "    CHANNELS 6 Zrotation Xposition Xrotation Yposition Yrotation Zposition",
    "    End Site { OFFSET 0 -1 0 }",
    "  }",
    "}",
    "MOTION",
    "Frames:\t2",
    "Frame   Time: 0.03333333333333333",
    "",
    "  " + " ".join(["0"] * 24) + "  ",
    "\t" + " ".join(str(k) for k in range(24)),
    "",
    "",
]))


def test_the_messy_text_reads_as_the_skeleton():
    hierarchy, motion = parse_bvh(MESSY_TEXT)
    assert hierarchy == SKELETON
    assert hierarchy.channel_count == 24 and motion.dtype == np.float64
    np.testing.assert_array_equal(motion, [[0.0] * 24, list(range(24))])
    assert np.signbit(hierarchy.joints[4].offset[2])  # -0.0 stays -0.0


def test_names_slices_and_index():
    assert SKELETON.names == ("Hips", "Spine", "Neck", "Head", "LeftArm", "LeftHand", "RightLeg")
    assert SKELETON.channel_count == 24
    assert SKELETON.channel_slice("Hips") == slice(0, 6)
    assert SKELETON.channel_slice("Neck") == slice(9, 9)
    assert SKELETON.channel_slice("Head") == slice(9, 12)
    assert SKELETON.channel_slice("RightLeg") == slice(18, 24)
    assert SKELETON.index("LeftHand") == 5
    with pytest.raises(KeyError, match="no joint named 'Tail'; the joints are: Hips, Spine, Neck, Head"):
        SKELETON.index("Tail")
    with pytest.raises(KeyError, match="Tail"):
        SKELETON.channel_slice("Tail")


def _assert_round_trip(hierarchy, motion):
    motion = np.asarray(motion, dtype=np.float64)
    text = format_bvh(hierarchy, motion)
    again, same = parse_bvh(text)
    assert again == hierarchy
    assert same.dtype == np.float64 and same.shape == motion.shape
    assert same.tobytes() == motion.tobytes()  # bit for bit, -0.0 included
    assert format_bvh(again, same) == text


finite = st.floats(allow_nan=False, allow_infinity=False)


@FEW
@given(arrays(np.float64, st.tuples(st.integers(0, 4), st.just(24)), elements=finite))
def test_round_trip_of_the_skeleton_with_random_motion(motion):
    _assert_round_trip(SKELETON, motion)


def test_round_trip_of_awkward_numbers():
    values = [0.1, -0.0, 5e-324, 1.7976931348623157e308, -2.2250738585072014e-308, 1 / 3, 1e16, 123456789.125]
    motion = np.resize(np.array(values), (3, 24))
    _assert_round_trip(SKELETON, motion)
    assert "\t\tJOINT Neck\n\t\t{\n\t\t\tOFFSET 0.0 0.5 0.0\n\t\t\tCHANNELS 0\n" in format_bvh(SKELETON, motion)


names = st.text(st.characters(blacklist_categories=("Z", "C")), max_size=6)
vectors = st.tuples(finite, finite, finite)


@st.composite
def hierarchies(draw):
    joints, path = [], []
    for k in range(draw(st.integers(1, 7))):
        del path[draw(st.integers(1, len(path))) if path else 0:]
        kind = draw(st.sampled_from(["none", "rotations", "positions", "all"]))
        pool = {"none": (), "rotations": CHANNEL_NAMES[3:], "positions": POS, "all": CHANNEL_NAMES}[kind]
        channels = tuple(draw(st.permutations(pool)))
        end = draw(st.none() | vectors)
        joints.append(BvhJoint(f"j{k}{draw(names)}", path[-1] if path else None, draw(vectors), channels, end))
        path.append(k)
    return BvhHierarchy(tuple(joints), draw(st.floats(0, 1e6)))


@FEW
@given(st.data())
def test_round_trip_of_random_hierarchies(data):
    hierarchy = data.draw(hierarchies())
    shape = (data.draw(st.integers(0, 3)), hierarchy.channel_count)
    _assert_round_trip(hierarchy, data.draw(arrays(np.float64, shape, elements=finite)))


def test_a_hierarchy_without_channels_and_a_sliding_joint():
    bare = BvhHierarchy((BvhJoint("a", None, (1, 2, 3)),), 0.5)
    for text in ("HIERARCHY\nROOT a\n{\nOFFSET 1 2 3\n}\nMOTION\nFrames: 3\nFrame Time: 0.5\n",
                 "HIERARCHY ROOT a { OFFSET 1 2 3 CHANNELS 0 }\nMOTION\nFrames: 3\nFrame Time: .5"):
        hierarchy, motion = parse_bvh(text)
        assert hierarchy == bare and motion.shape == (3, 0)
    _assert_round_trip(bare, np.zeros((3, 0)))
    slider = BvhHierarchy((BvhJoint("a", None, (1, 0, 0), ("Zposition", "Xposition", "Yposition")),), 0.5)
    _assert_round_trip(slider, [[1.0, 2.0, 3.0]])
    np.testing.assert_array_equal(joint_positions(slider, [1.0, 2.0, 3.0]), [[3.0, 3.0, 1.0]])


# --- forward kinematics -------------------------------------------------------------------------------------


def rx(deg):
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def ry(deg):
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rz(deg):
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


AXIS = {"Xrotation": rx, "Yrotation": ry, "Zrotation": rz}


@pytest.mark.parametrize("order", list(itertools.permutations(("Xrotation", "Yrotation", "Zrotation"))))
def test_each_rotation_order_composes_left_to_right(order):
    rng = np.random.default_rng(sum(map(ord, "".join(order))))
    for _ in range(5):
        angles = rng.uniform(-180, 180, 3)
        expected = AXIS[order[0]](angles[0]) @ AXIS[order[1]](angles[1]) @ AXIS[order[2]](angles[2])
        np.testing.assert_allclose(local_rotation(order, angles), expected, atol=1e-12)
        # the positions among the rotations are skipped, whatever their values
        mixed = (order[0], "Yposition", order[1], "Xposition", order[2], "Zposition")
        values = [angles[0], 7.0, angles[1], -3.0, angles[2], 1e6]
        np.testing.assert_allclose(local_rotation(mixed, values), expected, atol=1e-12)
    reversed_order = AXIS[order[2]](angles[2]) @ AXIS[order[1]](angles[1]) @ AXIS[order[0]](angles[0])
    assert not np.allclose(local_rotation(order, angles), reversed_order, atol=1e-3)  # the order matters


def test_zxy_is_rz_rx_ry_and_quarter_turns_are_exact():
    np.testing.assert_allclose(local_rotation(ZXY, [30, 40, 50]), rz(30) @ rx(40) @ ry(50), atol=1e-12)
    np.testing.assert_array_equal(local_rotation(ZXY, [90, 0, 0]), [[0, -1, 0], [1, 0, 0], [0, 0, 1]])
    np.testing.assert_array_equal(local_rotation(("Xrotation",), [-270]), [[1, 0, 0], [0, 0, -1], [0, 1, 0]])
    np.testing.assert_array_equal(local_rotation((), []), np.eye(3))


ARM = BvhHierarchy((
    BvhJoint("Shoulder", None, (1.0, 0.0, 0.0), ROOT6),
    BvhJoint("Elbow", 0, (1.0, 0.0, 0.0), ZXY, end_site=(1.0, 0.0, 0.0)),
), frame_time=0.04)


def test_a_two_joint_arm_by_hand():
    # at rest: the shoulder at its offset, the elbow 1 further along x, the hand 1 further
    np.testing.assert_array_equal(joint_positions(ARM, np.zeros(9)), [[1, 0, 0], [2, 0, 0]])
    np.testing.assert_array_equal(end_site_positions(ARM, np.zeros(9)), [[3, 0, 0]])
    # the shoulder turned 90 degrees about z: the arm points along +y; the elbow turned 90 more: the hand along -x
    frame = [0, 0, 0, 90, 0, 0, 90, 0, 0]
    np.testing.assert_allclose(joint_positions(ARM, frame), [[1, 0, 0], [1, 1, 0]], atol=1e-15)
    np.testing.assert_allclose(end_site_positions(ARM, frame), [[0, 1, 0]], atol=1e-15)
    # the root's position channels add to its offset: the whole arm moved by (0, 0, 5)
    frame = [0, 0, 5, 90, 0, 0, 0, 0, 0]
    np.testing.assert_allclose(joint_positions(ARM, frame), [[1, 0, 5], [1, 1, 5]], atol=1e-15)
    np.testing.assert_allclose(end_site_positions(ARM, frame), [[1, 2, 5]], atol=1e-15)
    # an elbow turned 90 degrees about y takes the hand from +x to -z
    np.testing.assert_allclose(end_site_positions(ARM, [0, 0, 0, 0, 0, 0, 0, 0, 90]), [[2, 0, -1]], atol=1e-15)


def _transform(R, t):
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, t
    return T


def test_the_skeleton_against_explicit_matrix_products():
    rng = np.random.default_rng(7)
    f = rng.uniform(-90, 90, 24)
    hips = _transform(rz(f[3]) @ rx(f[4]) @ ry(f[5]), [f[0], f[1], f[2]])
    spine = hips @ _transform(rz(f[6]) @ ry(f[7]) @ rx(f[8]), [0, 1.5, 0])
    neck = spine @ _transform(np.eye(3), [0, 0.5, 0])
    head = neck @ _transform(rx(f[9]) @ ry(f[10]) @ rz(f[11]), [0, 0.25, 0.125])
    arm = spine @ _transform(ry(f[12]) @ rx(f[13]) @ rz(f[14]), [0.5, 0.25, 0])
    hand = arm @ _transform(rz(f[15]) @ rx(f[16]) @ ry(f[17]), [1, 0, 0])
    leg = hips @ _transform(rz(f[18]) @ rx(f[20]) @ ry(f[22]), [-0.5 + f[19], -1 + f[21], f[23]])
    expected = np.array([hips, spine, neck, head, arm, hand, leg])
    np.testing.assert_allclose(joint_frames(SKELETON, f), expected, atol=1e-12)
    np.testing.assert_allclose(joint_positions(SKELETON, f), expected[:, :3, 3], atol=1e-12)
    ends = [head @ [0, 0.3, 0, 1], arm @ [0.1, 0, 0, 1], hand @ [0.25, 0, 0, 1], leg @ [0, -1, 0, 1]]
    np.testing.assert_allclose(end_site_positions(SKELETON, f), np.array(ends)[:, :3], atol=1e-12)


def test_bad_arguments_of_the_kinematics():
    with pytest.raises(ValueError, match=r"frame must have shape \(9,\), got shape \(8,\)"):
        joint_positions(ARM, np.zeros(8))
    with pytest.raises(ValueError, match="frame must be finite"):
        end_site_positions(ARM, [np.nan] * 9)
    with pytest.raises(TypeError, match="hierarchy must be a BvhHierarchy, got str"):
        joint_frames("ARM", np.zeros(9))
    with pytest.raises(ValueError, match=r"values must have shape \(3,\)"):
        local_rotation(ZXY, [1, 2])
    with pytest.raises(ValueError, match="channels must be distinct names among Xposition"):
        local_rotation(("Zrotation", "Zrotation"), [1, 2])
    with pytest.raises(ValueError, match="channels must be distinct names"):
        local_rotation(("Wrotation",), [1])
    with pytest.raises(TypeError, match="channels must be a sequence of channel names"):
        local_rotation("Zrotation", [1])


# --- malformed text -----------------------------------------------------------------------------------------

GOOD = "\n".join([
    "HIERARCHY",                                                                   # 1
    "ROOT Hips",                                                                   # 2
    "{",                                                                           # 3
    "\tOFFSET 0 0 0",                                                              # 4
    "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",    # 5
    "\tJOINT LeftArm",                                                             # 6
    "\t{",                                                                         # 7
    "\t\tOFFSET 1 0 0",                                                            # 8
    "\t\tCHANNELS 3 Zrotation Xrotation Yrotation",                                # 9
    "\t\tEnd Site",                                                                # 10
    "\t\t{",                                                                       # 11
    "\t\t\tOFFSET 1 0 0",                                                          # 12
    "\t\t}",                                                                       # 13
    "\t}",                                                                         # 14
    "}",                                                                           # 15
    "MOTION",                                                                      # 16
    "Frames: 2",                                                                   # 17
    "Frame Time: 0.04",                                                            # 18
    "0 0 0 0 0 0 0 0 0",                                                           # 19
    "1 2 3 4 5 6 7 8 9",                                                           # 20
]) + "\n"


def _edit(line, new):
    """GOOD with its line ``line`` (1-based) replaced by ``new`` (None: removed; a list: several lines)."""
    lines = GOOD.splitlines()
    lines[line - 1:line] = [] if new is None else [new] if isinstance(new, str) else new
    return "\n".join(lines) + "\n"


MALFORMED = {
    "missing brace": (_edit(7, None), 7, "expected '{' after 'JOINT LeftArm', found 'OFFSET'"),
    "unknown channel": (_edit(9, "CHANNELS 3 Zrot Xrotation Yrotation"), 9,
                        "unknown channel name(s) 'Zrot': expected names among Xposition, Yposition"),
    "wrong channel count": (_edit(9, "CHANNELS 4 Zrotation Xrotation Yrotation Xposition"), 9,
                            "expected 0, 3 or 6 channels after 'CHANNELS', found 4"),
    "fewer channel names": (_edit(9, "CHANNELS 3 Zrotation Xrotation"), 9,
                            "expected 3 channel names after 'CHANNELS 3', found 2"),
    "no channel count": (_edit(9, "CHANNELS Zrotation Xrotation Yrotation"), 9,
                         "expected a channel count after 'CHANNELS', found 'Zrotation'"),
    "repeated channel": (_edit(9, "CHANNELS 3 Zrotation Zrotation Yrotation"), 9, "channel(s) Zrotation listed twice"),
    "mixed three channels": (_edit(9, "CHANNELS 3 Xposition Xrotation Yrotation"), 9,
                             "expected 3 channels to be the three rotations or the three positions"),
    "duplicate name": (_edit(6, "JOINT Hips"), 6, "duplicate joint name 'Hips' (first at line 2)"),
    "no joint name": (_edit(6, "JOINT"), 6, "expected a joint name after 'JOINT' on its line, found none"),
    "frame count mismatch": (_edit(17, "Frames: 3"), 17, "expected 3 frame lines after 'Frames: 3', found 2"),
    "too many frames": (_edit(17, "Frames: 1"), 20, "expected 1 frame lines after 'Frames: 1' (line 17), found more"),
    "short frame line": (_edit(20, "1 2 3 4 5 6 7 8"), 20,
                         "motion row 1: expected 9 numbers (one per channel), found 8"),
    "long frame line": (_edit(19, "0 0 0 0 0 0 0 0 0 0"), 19, "motion row 0: expected 9 numbers"),
    "non-number": (_edit(20, "1 2 3 4 x 6 7 8 9"), 20, "motion row 1: expected a number, found 'x'"),
    "nan": (_edit(20, "1 2 3 4 nan 6 7 8 9"), 20, "motion row 1: expected a number, found 'nan'"),
    "underscore number": (_edit(19, "0 0 0 1_0 0 0 0 0 0"), 19, "motion row 0: expected a number, found '1_0'"),
    "overflow": (_edit(20, "1 2 3 4 1e999 6 7 8 9"), 20, "motion row 1: 1e999 overflows"),
    "two roots": (_edit(15, ["}", "ROOT Other", "{", "OFFSET 0 0 0", "}"]), 16,
                  "found a second 'ROOT': files with several ROOTs are not supported"),
    "missing MOTION": (_edit(16, None), 16, "expected 'MOTION' after the hierarchy, found 'Frames:'"),
    "junk after MOTION": (_edit(16, "MOTION 2"), 16, "expected nothing after 'MOTION' on its line, found '2'"),
    "empty file": ("", 1, "expected 'HIERARCHY' at the start, found the end of the file"),
    "blank file": ("\n  \n\t\n", 1, "expected 'HIERARCHY' at the start, found the end of the file"),
    "no HIERARCHY": (_edit(1, None), 1, "expected 'HIERARCHY' at the start, found 'ROOT'"),
    "JOINT for ROOT": (_edit(2, "JOINT Hips"), 2, "expected 'ROOT' after 'HIERARCHY', found 'JOINT'"),
    "cut short": ("\n".join(GOOD.splitlines()[:9]) + "\n\n", 9,
                  "expected 'JOINT', 'End Site' or '}' in 'JOINT LeftArm', found the end of the file"),
    "unclosed root": (_edit(15, None), 15, "expected 'JOINT', 'End Site' or '}' in 'ROOT Hips', found 'MOTION'"),
    "missing OFFSET": (_edit(8, None), 8, "expected 'OFFSET' in 'JOINT LeftArm', found 'CHANNELS'"),
    "short OFFSET": (_edit(8, "OFFSET 1 0"), 8, "expected 3 numbers after 'OFFSET', found '1 0'"),
    "bad OFFSET": (_edit(4, "OFFSET 0 zero 0"), 4, "expected 3 numbers after 'OFFSET', found '0 zero 0'"),
    "overflowing OFFSET": (_edit(4, "OFFSET 0 1e400 0"), 4, "OFFSET 0 1e400 0 overflows"),
    "End Sight": (_edit(10, "End Sight"), 10, "expected 'Site' after 'End', found 'Sight'"),
    "two End Sites": (_edit(13, ["}", "End Site", "{", "OFFSET 0 0 0", "}"]), 14,
                      "'JOINT LeftArm' has a second End Site"),
    "End Site not closed": (_edit(13, "JOINT Finger"), 13,
                            "expected '}' closing the End Site of 'JOINT LeftArm', found 'JOINT'"),
    "Frames not a number": (_edit(17, "Frames: two"), 17, "expected a whole number after 'Frames:', found 'two'"),
    "no Frames": (_edit(17, None), 17, "expected 'Frames: <count>' after line 16, found 'Frame Time: 0.04'"),
    "no Frame Time": (_edit(18, None), 18, "expected 'Frame Time: <seconds>' after line 17, found '0 0 0 0"),
    "negative Frame Time": (_edit(18, "Frame Time: -0.04"), 18,
                            "expected a finite number of seconds >= 0 after 'Frame Time:', found '-0.04'"),
    "nothing after MOTION": ("\n".join(GOOD.splitlines()[:16]), 16,
                             "expected 'Frames: <count>' after line 16, found the end of the file"),
}


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_malformed_text_names_the_line(case):
    text, line, message = MALFORMED[case]
    with pytest.raises(BvhError, match=f"^line {line}: " + re.escape(message)) as info:
        parse_bvh(text)
    assert info.value.line == line and isinstance(info.value, ValueError)


def test_the_good_text_and_crlf_give_the_same():
    hierarchy, motion = parse_bvh(GOOD)
    assert parse_bvh(GOOD.replace("\n", "\r\n"))[0] == hierarchy
    np.testing.assert_array_equal(motion, [[0] * 9, list(range(1, 10))])
    with pytest.raises(BvhError, match=r"^line 20: motion row 1: expected 9"):
        parse_bvh(_edit(20, "1 2 3 4 5 6 7 8").replace("\n", "\r\n"))
    with pytest.raises(TypeError, match="text must be a str"):
        parse_bvh(GOOD.encode())


# --- the data classes ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("kwargs, error, message", [
    ({"name": "Left Arm"}, ValueError, "name must be one word"),
    ({"name": ""}, ValueError, "name must be one word"),
    ({"name": "{"}, ValueError, "name must be one word"),
    ({"name": 3}, ValueError, "name must be one word"),
    ({"parent": -1}, ValueError, "parent of 'a' must be None or an index >= 0, got -1"),
    ({"parent": True}, ValueError, "parent of 'a' must be None or an index"),
    ({"parent": 1.0}, ValueError, "parent of 'a' must be None or an index"),
    ({"offset": (0, 0)}, ValueError, r"offset of 'a' must have shape \(3,\)"),
    ({"offset": (0, np.inf, 0)}, ValueError, "offset of 'a' must be finite"),
    ({"channels": "Zrotation"}, TypeError, "channels of 'a' must be a sequence of channel names"),
    ({"channels": ("Zrotation",)}, ValueError, "channels of 'a': expected 0, 3 or 6 channels, found 1"),
    ({"channels": ("zrotation", "x", "y")}, ValueError, "channels of 'a': unknown channel name"),
    ({"end_site": (1, 2)}, ValueError, r"end_site of 'a' must have shape \(3,\)"),
])
def test_bad_joints(kwargs, error, message):
    args = {"name": "a", "parent": None, "offset": (0, 0, 0), "channels": ZXY} | kwargs
    with pytest.raises(error, match=message):
        BvhJoint(**args)


def test_bad_hierarchies():
    root, child = BvhJoint("a", None, (0, 0, 0)), BvhJoint("b", 0, (0, 0, 0))
    with pytest.raises(ValueError, match="at least one BvhJoint"):
        BvhHierarchy((), 0.1)
    with pytest.raises(ValueError, match=r"joints\[1\] \('c'\) has parent None: joints\[0\] is the one ROOT"):
        BvhHierarchy((root, BvhJoint("c", None, (0, 0, 0))), 0.1)
    with pytest.raises(ValueError, match=r"joints\[0\] \('b'\) has parent 0"):
        BvhHierarchy((child,), 0.1)
    with pytest.raises(ValueError, match=r"joints\[1\] and joints\[2\] are 'b'"):
        BvhHierarchy((root, child, BvhJoint("b", 1, (0, 0, 0))), 0.1)
    deep = BvhJoint("c", 1, (0, 0, 0))
    BvhHierarchy((root, child, deep, BvhJoint("d", 0, (0, 0, 0))), 0.1)  # back up to the root: fine
    with pytest.raises(ValueError, match=r"joints\[3\] \('e'\) has parent 1, which is neither joints\[2\]"):
        BvhHierarchy((root, child, BvhJoint("d", 0, (0, 0, 0)), BvhJoint("e", 1, (0, 0, 0))), 0.1)
    with pytest.raises(ValueError, match="depth-first file order"):
        BvhHierarchy((root, BvhJoint("b", 5, (0, 0, 0))), 0.1)
    with pytest.raises(TypeError, match=r"joints\[1\] must be a BvhJoint, got tuple"):
        BvhHierarchy((root, ("b", 0)), 0.1)
    with pytest.raises(ValueError, match="frame_time must be >= 0"):
        BvhHierarchy((root,), -1)
    with pytest.raises(ValueError, match="frame_time must be finite"):
        BvhHierarchy((root,), np.nan)


# --- writing ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("hierarchy, motion, error, message", [
    ("not a hierarchy", np.zeros((1, 9)), TypeError, "hierarchy must be a BvhHierarchy, got str"),
    (ARM, np.zeros((2, 8)), ValueError, r"motion must have shape \(frames, 9\) .* got shape \(2, 8\)"),
    (ARM, np.zeros(9), ValueError, r"motion must have shape \(frames, 9\) .* got shape \(9,\)"),
    (ARM, np.zeros((1, 1, 9)), ValueError, r"got shape \(1, 1, 9\)"),
    (ARM, [[0.0] * 8 + [np.nan]], ValueError, "motion must be finite .* got nan at row 0, column 8"),
    (ARM, np.full((2, 9), np.inf), ValueError, "got inf at row 0, column 0"),
    (ARM, np.zeros((1, 9), complex), TypeError, "motion must be real numbers, got complex values"),
    (ARM, [["0"] * 9], TypeError, "motion must be real numbers"),
    (ARM, None, TypeError, "motion must be an array of real numbers, got None"),
    (ARM, [[0.0] * 9, [0.0] * 8], ValueError, "motion must be a rectangular array"),
])
def test_bad_arguments_of_format_and_write(tmp_path, hierarchy, motion, error, message):
    with pytest.raises(error, match=message):
        format_bvh(hierarchy, motion)
    target = tmp_path / "arm.bvh"
    target.write_text("old", encoding="utf-8")
    with pytest.raises(error, match=message):
        write_bvh(target, hierarchy, motion)
    assert target.read_text(encoding="utf-8") == "old" and os.listdir(tmp_path) == ["arm.bvh"]


def test_write_then_read(tmp_path):
    motion = np.random.default_rng(3).normal(size=(5, 24)) * 100
    target = tmp_path / "skeleton.bvh"
    write_bvh(target, SKELETON, motion)
    assert os.listdir(tmp_path) == ["skeleton.bvh"]
    assert target.read_bytes() == format_bvh(SKELETON, motion).encode()  # "\n" line ends, UTF-8
    hierarchy, again = read_bvh(target)
    assert hierarchy == SKELETON and again.tobytes() == motion.tobytes()
    write_bvh(str(target), ARM, np.zeros((1, 9)))  # replaced whole
    assert read_bvh(str(target))[0] == ARM and os.listdir(tmp_path) == ["skeleton.bvh"]
    target.write_bytes(MESSY_TEXT.encode("utf-8"))  # CRLF and a byte order mark are read as such
    assert read_bvh(target)[0] == SKELETON


def test_a_failed_rename_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    target = tmp_path / "arm.bvh"
    target.write_text("old", encoding="utf-8")

    def refuse(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", refuse)
    with pytest.raises(OSError, match="disk full"):
        write_bvh(target, ARM, np.zeros((3, 9)))
    monkeypatch.undo()
    assert target.read_text(encoding="utf-8") == "old" and os.listdir(tmp_path) == ["arm.bvh"]


def test_read_errors_name_the_path(tmp_path):
    path = tmp_path / "bad.bvh"
    path.write_text(_edit(17, "Frames: 3").replace("\n", "\r\n"), encoding="utf-8", newline="")
    with pytest.raises(BvhError, match=re.escape(f"{path}: line 17: expected 3 frame lines")) as info:
        read_bvh(path)
    assert info.value.line == 17
    path.write_bytes(b"HIERARCHY\n\xff\xfe")
    with pytest.raises(BvhError, match=re.escape(f"{path}: not UTF-8 text (byte 10")):
        read_bvh(path)
    with pytest.raises(FileNotFoundError, match="missing.bvh"):
        read_bvh(tmp_path / "missing.bvh")
