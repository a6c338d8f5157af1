"""Why a pick tested what it tested: the bounding boxes of :func:`course.picking.pick`, node by node.

:func:`course.picking.pick` descends the hierarchy and skips a subtree when the ray misses
its bounding box; it only counts its tests (``PickStats``). :func:`trace_pick` replays the
same descent with public pieces (``Node.walk``, ``Node.bounds``, ``intersect_box``) and says,
for every node, whether its box was tested and hit, tested and missed (its subtree skipped),
or never tested because an ancestor's box was missed. Its counts equal ``pick``'s (the tests
check this on random rays), and the hit it reports is ``pick``'s own.

>>> from course.picking import Node, Ray, Sphere
>>> from course.maths.transforms import trans3
>>> scene = Node("scene", None, [], [Node("a", None, [Sphere([0, 0, 0], 1)], [Node("a1", trans3(0, 0, 3),
...                                   [Sphere([0, 0, 0], 0.5)])]), Node("b", trans3(5, 0, 0), [Sphere([0, 0, 0], 1)])])
>>> trace = trace_pick(scene, Ray([0, 0, 10], [0, 0, -1]))
>>> [(b.path, b.result) for b in trace.boxes if b.kind == "subtree"]
[(('scene',), 'hit'), (('scene', 'a'), 'hit'), (('scene', 'a', 'a1'), 'hit'), (('scene', 'b'), 'missed')]
>>> trace.hit.path, trace.box_tests, trace.primitive_tests
(('scene', 'a', 'a1'), 5, 2)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from course.picking import Hit, Node, PickStats, intersect_box, pick

__all__ = ["BoxTest", "PickTrace", "scene_boxes", "trace_pick"]


@dataclass(frozen=True)
class BoxTest:
    """One bounding box of a pick: the node's ``path``, world ``lo``/``hi``, and what happened to it.

    ``kind`` is ``"subtree"`` (the box around the node and everything below it) or ``"own"``
    (around the node's own primitives, tested when it also has children); ``result`` is
    ``"hit"``, ``"missed"`` or ``"skipped"`` (not tested: an ancestor's box was missed).
    """

    path: tuple
    kind: str
    lo: np.ndarray
    hi: np.ndarray
    result: str


@dataclass(frozen=True)
class PickTrace:
    """A pick explained: ``hit`` (``pick``'s result, or None), every :class:`BoxTest`, the counts."""

    hit: Hit | None
    boxes: tuple
    box_tests: int
    primitive_tests: int
    primitives_tested: tuple  # paths of the nodes whose primitives were tested

    @property
    def skipped(self) -> int:
        """Subtree boxes never tested because an ancestor's box was missed."""
        return sum(1 for b in self.boxes if b.kind == "subtree" and b.result == "skipped")

    @property
    def missed(self) -> int:
        return sum(1 for b in self.boxes if b.result == "missed")


def _world_box(parent_world, node):
    """The box ``pick`` tests for ``node``'s subtree, in world coordinates (None: nothing below)."""
    return Node("world", parent_world, (), (node,)).bounds


def scene_boxes(root) -> list:
    """``[(path, subtree_box, own_box)]`` in drawing order, world coordinates, as ``pick`` tests them.

    ``subtree_box`` is None for a node with nothing below it; ``own_box`` is None unless the node
    has both primitives and children. Compute it once per scene (scenes are immutable) and pass
    it to :func:`trace_pick`.
    """
    if not isinstance(root, Node):
        raise TypeError(f"root must be a Node, got {type(root).__name__}")
    out = []
    for path, W, node in root.walk():
        parent_world = W @ node.inverse
        own = (_world_box(parent_world, Node(node.name, node.transform, node.primitives))
               if node.primitives and node.children else None)
        out.append((path, _world_box(parent_world, node), own, len(node.primitives)))
    return out


def trace_pick(root, ray, *, boxes=None) -> PickTrace:
    """Replay :func:`course.picking.pick` on ``root`` with ``ray`` (world), box by box.

    ``boxes`` is :func:`scene_boxes` of ``root`` (computed here when not given).
    """
    boxes_of = scene_boxes(root) if boxes is None else boxes
    tests, prims, n_box, n_prim = [], [], 0, 0
    missed_paths = []
    for path, sub, own, n_primitives in boxes_of:
        if sub is None:
            continue  # nothing to hit below: pick tests no box here
        if any(path[: len(m)] == m for m in missed_paths):
            tests.append(BoxTest(path, "subtree", *sub, "skipped"))
            continue
        n_box += 1
        if intersect_box(ray, *sub) is None:
            tests.append(BoxTest(path, "subtree", *sub, "missed"))
            missed_paths.append(path)
            continue
        tests.append(BoxTest(path, "subtree", *sub, "hit"))
        if not n_primitives:
            continue
        test = True
        if own is not None:  # a node with children tests the box of its own primitives too
            n_box += 1
            test = intersect_box(ray, *own) is not None
            tests.append(BoxTest(path, "own", *own, "hit" if test else "missed"))
        if test:
            n_prim += n_primitives
            prims.append(path)
    stats = PickStats()
    hit = pick(root, ray, stats=stats)
    if (stats.box_tests, stats.primitive_tests) != (n_box, n_prim):  # the replay must be the pick's descent
        raise RuntimeError(f"trace_pick disagrees with pick: {n_box} box and {n_prim} primitive tests, "
                           f"pick made {stats.box_tests} and {stats.primitive_tests}")
    return PickTrace(hit, tuple(tests), n_box, n_prim, tuple(prims))
