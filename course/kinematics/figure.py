"""Figures: articulated trees of bones, in 2D or 3D, and their forward kinematics and Jacobians.

A chain has one end; a figure (a character, a hand, a robot with two arms) is a tree. Each
:class:`Bone` hangs from a parent bone (the root from the world): its joint sits at ``offset``
in the parent's frame (after the parent's motion), and its degrees of freedom (``dofs``, each a
:class:`~course.kinematics.chain.Joint` without a link: revolute or prismatic, with limits) move it
in the order listed. ``q`` has one entry per degree of freedom, bones in order, in radians and
lengths as for a chain.

A point of the figure is named by a bone and a fraction ``s`` (as ``link=(i, s)`` names a point of a
chain's link): ``s = 1`` is the bone's joint, ``s = 0`` its parent's, between them the bone itself.
Its Jacobian has a column per degree of freedom; the columns of the degrees of freedom that do
not move it (those of bones that are not on its path from the root) are zero.

A BVH file (:mod:`course.kinematics.bvh`) reads into a figure and its motion
(:meth:`Figure.from_bvh`); a chain becomes the figure of one branch (:meth:`Figure.from_chain`).

>>> import numpy as np
>>> spine = Bone("spine", None, (0, 0), (Joint.revolute(0, limits=(-1, 1)),))
>>> left = Bone("left", "spine", (1, 0.5), (Joint.revolute(0),))
>>> right = Bone("right", "spine", (1, -0.5), (Joint.revolute(0),))
>>> hands = [Bone("left_hand", "left", (1, 0), ()), Bone("right_hand", "right", (1, 0), ())]
>>> figure = Figure([spine, left, right, *hands], dim=2)
>>> figure.n, figure.point([0, np.pi / 2, 0], "left_hand").round(12).tolist()
(3, [1.0, 1.5])
>>> figure.jacobian([0, 0, 0], "left_hand").round(12)  # the right arm's joint does not move the left hand
array([[-0.5,  0. ,  0. ],
       [ 2. ,  1. ,  0. ]])
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from course._validate import _short, as_finite, as_q, as_scalar, as_sequence, check_magnitude
from course.kinematics.chain import MAX_MAGNITUDE, Chain, Joint, _check_dim, _check_transform

__all__ = ["Bone", "Figure"]

_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}
END_SUFFIX = "_end"  # a BVH End Site is the bone "<its joint>_end"


@dataclass(frozen=True)
class Bone:
    """One bone: its joint at ``offset`` in the parent's frame, moved by ``dofs`` in order.

    ``parent`` is the parent bone's name (None for the root); ``dofs`` are :class:`Joint` objects
    of length 0 (a figure's lengths are its offsets).

    >>> Bone("elbow", "shoulder", (1.0, 0.0), (Joint.revolute(0),)).offset
    (1.0, 0.0)
    """

    name: str
    parent: str | None
    offset: tuple
    dofs: tuple = ()

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"a bone's name must be a non-empty string, got {_short(self.name)}")
        if self.parent is not None and not isinstance(self.parent, str):
            raise ValueError(f"bone {self.name!r}: parent must be a bone's name or None, got {_short(self.parent)}")
        offset = check_magnitude(as_finite(self.offset, f"bone {self.name!r}: offset", shape=(None,)),
                                 f"bone {self.name!r}: offset", MAX_MAGNITUDE)
        if offset.size not in (2, 3):
            raise ValueError(f"bone {self.name!r}: offset must have 2 or 3 components, got {offset.tolist()}")
        object.__setattr__(self, "offset", tuple(float(x) for x in offset))
        dofs = as_sequence(self.dofs, f"bone {self.name!r}: dofs", "a sequence of Joint")
        for k, dof in enumerate(dofs):
            if not isinstance(dof, Joint):
                raise TypeError(f"bone {self.name!r}: dofs[{k}] must be a Joint, got {type(dof).__name__}")
            if dof.length != 0.0:
                raise ValueError(f"bone {self.name!r}: dofs[{k}] has a link of length {dof.length}; a figure's "
                                 "lengths are its bones' offsets (use Joint.revolute(0) or Joint.prismatic())")
        object.__setattr__(self, "dofs", dofs)


@dataclass(frozen=True, eq=False)
class Figure:
    """An immutable tree of :class:`Bone`, in 2D or 3D; the root first, every parent before its children.

    ``base`` (a ``(d+1, d+1)`` rigid transform) places the root in the world, as for a chain.
    """

    bones: tuple
    dim: int = 3
    base: np.ndarray | None = None
    _c: dict = field(init=False, repr=False)

    def __post_init__(self):
        object.__setattr__(self, "dim", _check_dim(self.dim))
        bones = as_sequence(self.bones, "bones", "a sequence of Bone")
        if not bones:
            raise ValueError("bones must contain at least the root Bone")
        index: dict[str, int] = {}
        parents = []
        for i, b in enumerate(bones):
            if not isinstance(b, Bone):
                raise TypeError(f"bones[{i}] must be a Bone, got {type(b).__name__}")
            if b.name in index:
                raise ValueError(f"bones[{i}]: the name {b.name!r} is used twice")
            if (b.parent is None) != (i == 0):
                raise ValueError(f"bones[{i}] ({b.name!r}): the first bone, and only it, is the root (parent None)")
            if b.parent is not None and b.parent not in index:
                raise ValueError(f"bones[{i}] ({b.name!r}): its parent {b.parent!r} must be a bone listed before it")
            if len(b.offset) != self.dim:
                raise ValueError(f"bones[{i}] ({b.name!r}): offset must have {self.dim} components in a "
                                 f"{self.dim}D figure, got {len(b.offset)}")
            for k, dof in enumerate(b.dofs):
                if self.dim == 2 and dof.is_revolute and abs(abs(dof.axis[2]) - 1.0) > 1e-12:
                    raise ValueError(f"bone {b.name!r}: dofs[{k}] of a 2D figure must rotate about z, got {dof.axis}")
                if self.dim == 2 and not dof.is_revolute and abs(dof.axis[2]) > 1e-12:
                    raise ValueError(f"bone {b.name!r}: dofs[{k}] of a 2D figure must slide in the plane, "
                                     f"got {dof.axis}")
            index[b.name] = i
            parents.append(-1 if b.parent is None else index[b.parent])
        object.__setattr__(self, "bones", bones)
        base = _check_transform(self.base, self.dim, "base")  # as a chain's base
        base.setflags(write=False)
        object.__setattr__(self, "base", base)
        dofs = [dof for b in bones for dof in b.dofs]
        owner = np.array([i for i, b in enumerate(bones) for _ in b.dofs], dtype=int)
        moves = np.zeros((len(bones), len(dofs)), dtype=bool)  # moves[b, k]: dof k is on bone b's path
        for i, p in enumerate(parents):
            if p >= 0:
                moves[i] = moves[p]
            moves[i, owner == i] = True
        limits = np.array([d.limits for d in dofs], dtype=float).reshape(-1, 2)
        limits.setflags(write=False)
        moves.setflags(write=False)
        revolute = np.array([d.is_revolute for d in dofs], dtype=bool)
        d = self.dim  # the kernel works in 3D (a 2D figure lies in z = 0): the base and offsets lifted once
        base3 = np.eye(4)
        base3[:d, :d], base3[:d, 3] = base[:d, :d], base[:d, d]
        offsets3 = np.zeros((len(bones), 3))
        offsets3[:, :d] = [b.offset for b in bones]
        object.__setattr__(self, "_c", {"index": index, "parents": tuple(parents), "dofs": tuple(dofs),
                                        "revolute": revolute, "base3": base3, "offsets3": offsets3,
                                        "axes": np.array([dof.axis for dof in dofs], dtype=float).reshape(-1, 3),
                                        "owner": owner, "moves": moves, "limits": limits})

    # -- description ----------------------------------------------------------------------
    @property
    def n(self) -> int:
        """The number of degrees of freedom (the length of ``q``)."""
        return len(self._c["dofs"])

    @property
    def names(self) -> list[str]:
        """The bones' names, in order."""
        return [b.name for b in self.bones]

    @property
    def limits(self) -> np.ndarray:
        """``(n, 2)`` the lower and upper limit of each degree of freedom (read-only)."""
        return self._c["limits"]

    def parent(self, name: str) -> str | None:
        """The name of the bone ``name`` hangs from (None for the root)."""
        return self.bones[self._bone(name)].parent

    def path(self, name: str) -> list[str]:
        """The bones from the root to ``name``, as chapter 10 shows a hierarchy path.

        >>> Figure.from_chain(__import__("course").planar_chain([1, 1])).path("end")
        ['j0', 'j1', 'end']
        """
        i, out = self._bone(name), []
        while i >= 0:
            out.append(self.bones[i].name)
            i = self._c["parents"][i]
        return out[::-1]

    def __repr__(self) -> str:
        return f"Figure({len(self.bones)} bones, n={self.n}, dim={self.dim})"

    def _bone(self, name) -> int:
        index = self._c["index"].get(name) if isinstance(name, str) else None
        if index is None:
            raise ValueError(f"name must be a bone of this figure ({', '.join(self.names)}), got {_short(name)}")
        return index

    # -- kinematics -----------------------------------------------------------------------
    def _world(self, Q):
        """Every bone's frame after its motion (``R (..., b, 3, 3)``, ``p (..., b, 3)``), and each degree of
        freedom's world axis ``w (..., n, 3)`` and pivot ``o (..., n, 3)``, for poses ``Q (..., n)``."""
        batch = Q.shape[:-1]
        nb = len(self.bones)
        R = np.empty(batch + (nb, 3, 3))
        p = np.empty(batch + (nb, 3))
        w = np.empty(batch + (self.n, 3))
        o = np.empty(batch + (self.n, 3))
        c = self._c
        base = c["base3"]
        k = 0
        for i, bone in enumerate(self.bones):
            parent = c["parents"][i]
            offset = c["offsets3"][i]
            if parent < 0:
                Rk = np.broadcast_to(base[:3, :3], batch + (3, 3))
                pk = np.broadcast_to(base[:3, 3] + base[:3, :3] @ offset, batch + (3,))
            else:
                Rk, pk = R[..., parent, :, :], p[..., parent, :] + R[..., parent, :, :] @ offset
            for dof in bone.dofs:
                axis = c["axes"][k]
                w[..., k, :] = Rk @ axis
                o[..., k, :] = pk
                x = Q[..., k]
                if dof.is_revolute:
                    Rk = Rk @ _rodrigues(axis, x)
                else:
                    pk = pk + w[..., k, :] * x[..., None]
                k += 1
            R[..., i, :, :] = Rk
            p[..., i, :] = pk
        return R, p, w, o

    def _joints(self, Q) -> np.ndarray:
        """Every bone's joint ``(..., bones, d)`` at poses ``Q`` (the points ``(name, 1)``), without Jacobians."""
        return self._world(Q)[1][..., : self.dim]

    def _q(self, q) -> np.ndarray:
        return check_magnitude(as_q(q, self.n, batch=True), "q", MAX_MAGNITUDE)

    def _where(self, name, s):
        i = self._bone(name)
        s = as_scalar(s, "s")
        if not 0.0 <= s <= 1.0:
            raise ValueError(f"s must be a fraction of the bone in [0, 1], got {s}")
        if self._c["parents"][i] < 0 and s != 1.0:
            raise ValueError(f"s must be 1 for the root {name!r}: it hangs from no bone")
        return i, s

    def frames(self, q) -> np.ndarray:
        """World frame of every bone after its motion: ``(bones, d+1, d+1)`` (batched ``(B, bones, d+1, d+1)``)."""
        q = self._q(q)
        R, p, _, _ = self._world(q)
        d = self.dim
        out = np.zeros(q.shape[:-1] + (len(self.bones), d + 1, d + 1))
        out[..., :d, :d] = R[..., :d, :d]
        out[..., :d, d] = p[..., :d]
        out[..., d, d] = 1.0
        return out

    def point_and_jacobian(self, q, name: str, s: float = 1.0):
        """``(point(q, name, s), jacobian(q, name, s))`` computed together."""
        where = [self._where(name, s)]
        P, J = self._points_and_jacobians(self._q(q), where)
        return P[..., 0, :], J[..., 0, :, :]

    def _points_and_jacobians(self, Q, where):
        """Points ``(..., k, d)`` and Jacobians ``(..., k, d, n)`` of ``where`` (``[(bone index, s)]``, checked)
        at the poses ``Q (..., n)``, from one pass of forward kinematics."""
        _, p, w, o = self._world(Q)
        revolute = self._c["revolute"]
        P = np.empty(Q.shape[:-1] + (len(where), 3))
        J = np.empty(Q.shape[:-1] + (len(where), 3, self.n))
        for k, (i, s) in enumerate(where):
            parent = self._c["parents"][i]
            x = p[..., i, :] if s == 1.0 else (1.0 - s) * p[..., parent, :] + s * p[..., i, :]
            own = self._c["owner"] == i
            # a dof of the bone itself moves only the bone's joint, so the point by s of its motion
            tip = np.where(own[:, None], p[..., i, None, :], x[..., None, :])
            cols = np.where(revolute[:, None], np.cross(w, tip - o), w)
            cols = np.where(own[:, None], s * cols, cols)
            cols = np.where(self._c["moves"][i][:, None], cols + 0.0, 0.0)  # "+ 0.0": no -0 printed
            P[..., k, :] = x
            J[..., k, :, :] = np.swapaxes(cols, -1, -2)
        return P[..., : self.dim], J[..., : self.dim, :]

    def point(self, q, name: str, s: float = 1.0) -> np.ndarray:
        """World position ``(d,)`` (batched ``(B, d)``) of the point at fraction ``s`` of bone ``name``.

        >>> Figure.from_chain(__import__("course").planar_chain([2, 2])).point([0, 0], "j1", 0.5).tolist()
        [1.0, 0.0]
        """
        return self.point_and_jacobian(q, name, s)[0]

    def jacobian(self, q, name: str, s: float = 1.0) -> np.ndarray:
        """Jacobian ``(d, n)`` (batched ``(B, d, n)``) of :meth:`point`: zero columns off its path."""
        return self.point_and_jacobian(q, name, s)[1]

    def _solve(self, targets, q0, **kwargs):
        """What :func:`course.solve` does with a figure (:func:`course.kinematics.figure_solve.solve_figure`)."""
        from course.kinematics.figure_solve import solve_figure

        return solve_figure(self, targets, q0, **kwargs)

    def _solve_many(self, targets, q0, **kwargs):
        """What :func:`course.solve_many` does with a figure (``figure_solve.solve_many_figure``)."""
        from course.kinematics.figure_solve import solve_many_figure

        return solve_many_figure(self, targets, q0, **kwargs)

    # -- other forms ----------------------------------------------------------------------
    @classmethod
    def from_chain(cls, chain: Chain) -> Figure:
        """The figure of one branch equal to ``chain``: bone ``j{k}`` (or the joint's name) is joint ``k``, and
        ``"end"`` the end point; the point ``(j{k+1}, s)`` (``("end", s)`` for the last) is the chain's
        ``link=(k, s)`` where joints ``k`` and ``k + 1`` are revolute (a chain's link runs between the joints'
        pivots, before their slides; a bone from its parent's joint to its own, after them); the end
        point and its Jacobian always.

        >>> Figure.from_chain(__import__("course").planar_chain([1, 1])).names
        ['j0', 'j1', 'end']
        """
        if not isinstance(chain, Chain):
            raise TypeError(f"chain must be a course.Chain, got {type(chain).__name__}")
        d = chain.dim
        names = [j.name or f"j{k}" for k, j in enumerate(chain.joints)]
        if len(set(names)) < len(names) or "end" in names:
            raise ValueError(f"the chain's joint names must be distinct and not 'end', got {names}")
        bones, parent, offset = [], None, np.zeros(d)
        for k, j in enumerate(chain.joints):
            dof = Joint(j.kind, j.axis, 0.0, j.limits, j.name)
            bones.append(Bone(names[k], parent, tuple(offset), (dof,)))
            parent, offset = names[k], np.eye(d)[0] * j.length
        tip = chain.tip
        if not np.allclose(tip[:d, :d], np.eye(d)):
            raise ValueError("a chain whose tip rotates the end frame has no figure (a figure's points carry no "
                             "frame of their own)")
        bones.append(Bone("end", parent, tuple(offset + tip[:d, d])))
        return cls(bones, dim=d, base=chain.base)

    @classmethod
    def from_bvh(cls, path):
        """``(figure, motion)`` from a BVH file: one bone per joint (its channels are its degrees of freedom,
        in the file's order), an End Site is the bone ``"<joint>_end"``; ``motion (frames, n)`` in radians
        and the file's length unit.
        """
        from course.kinematics.bvh import read_bvh

        hierarchy, motion = read_bvh(path)
        bones = []
        for joint in hierarchy.joints:
            dofs = tuple(Joint.prismatic(_AXES[c[0]], name=f"{joint.name}.{c}") if c.endswith("position")
                         else Joint.revolute(0.0, _AXES[c[0]], name=f"{joint.name}.{c}") for c in joint.channels)
            parent = None if joint.parent is None else hierarchy.joints[joint.parent].name
            bones.append(Bone(joint.name, parent, joint.offset, dofs))
            if joint.end_site is not None:
                bones.append(Bone(joint.name + END_SUFFIX, joint.name, joint.end_site))
        figure = cls(bones, dim=3)
        figure._c["frame_time"] = hierarchy.frame_time
        rotation = np.array([c.endswith("rotation") for j in hierarchy.joints for c in j.channels], dtype=bool)
        q = np.where(rotation, np.deg2rad(motion), motion) if motion.size else motion.reshape(-1, figure.n)
        return figure, q

    def to_bvh(self, path, motion, *, frame_time: float | None = None) -> None:
        """Write the figure and ``motion (frames, n)`` as a BVH file (angles in degrees, each written as
        the shortest decimal that reads back to the same radians).

        The figure must have the shape a BVH file can hold: 3D, no ``base``, each bone 0, 3 or 6
        degrees of freedom about or along x, y, z, and a ``"<joint>_end"`` bone only as an End Site.
        """
        from course.kinematics.bvh import BvhHierarchy, BvhJoint, write_bvh

        if self.dim != 3 or not np.array_equal(self.base, np.eye(4)):
            raise ValueError("only a 3D figure without a base transform can be written as BVH")
        motion = as_finite(motion, "motion")
        if motion.ndim != 2 or motion.shape[1] != self.n:
            raise ValueError(f"motion must have shape (frames, {self.n}), got {motion.shape}")
        names = {tuple(v): k for k, v in _AXES.items()}
        joints, rows, channels_of = [], {}, []
        for b in self.bones:
            parent = None if b.parent is None else rows[b.parent]
            if b.name.endswith(END_SUFFIX) and b.parent == b.name[: -len(END_SUFFIX)] and not b.dofs:
                j = joints[parent]
                joints[parent] = BvhJoint(j.name, j.parent, j.offset, j.channels, b.offset)
                continue
            channels = []
            for dof in b.dofs:
                if tuple(dof.axis) not in names:
                    raise ValueError(f"bone {b.name!r}: a degree of freedom about or along {dof.axis} is no BVH "
                                     "channel (only the x, y and z axes are)")
                channels.append(names[tuple(dof.axis)] + ("rotation" if dof.is_revolute else "position"))
            rows[b.name] = len(joints)
            joints.append(BvhJoint(b.name, parent, b.offset, tuple(channels), None))
            channels_of.extend(c.endswith("rotation") for c in channels)
        time = self._c.get("frame_time", 1 / 30) if frame_time is None else as_scalar(frame_time, "frame_time",
                                                                                       nonnegative=True)
        hierarchy = BvhHierarchy(tuple(joints), float(time))  # checks the channel counts and the names
        rotation = np.array(channels_of, dtype=bool)
        values = motion.copy()
        values[:, rotation] = _degrees(motion[:, rotation])
        write_bvh(path, hierarchy, values)


def _rodrigues(axis, x):
    """``(..., 3, 3)`` rotations by ``x`` radians about the unit ``axis``: ``c I + s K + (1 - c) a a^T``."""
    c, s = np.cos(x)[..., None, None], np.sin(x)[..., None, None]
    K = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return c * np.eye(3) + s * K + (1.0 - c) * np.outer(axis, axis)


def _degrees(radians: np.ndarray) -> np.ndarray:
    """Degrees whose ``deg2rad`` is exactly ``radians``: the shortest decimal that has it (roundings of
    ``rad2deg`` first, then the doubles a few ulps around it), else ``rad2deg``. An angle read from a
    file is written back as it was; one computed is read back within an ulp."""
    target = np.array(radians, dtype=float).reshape(-1)  # a C-ordered copy: flat below is a copy, not a view
    flat = np.rad2deg(target)
    todo = np.arange(flat.size)
    for digits in range(1, 18):
        if not todo.size:
            break
        trial = np.array([float(f"{d:.{digits}g}") for d in flat[todo].tolist()])
        hit = np.deg2rad(trial) == target[todo]
        flat[todo[hit]] = trial[hit]
        todo = todo[~hit]
    for k in todo.tolist():  # rad2deg is off by an ulp or more: the double that maps back is near it
        near = [flat[k]]
        for _ in range(4):
            near = [np.nextafter(near[0], -np.inf), *near, np.nextafter(near[-1], np.inf)]
        good = [x for x in near if np.deg2rad(x) == target[k]]
        if good:
            flat[k] = min(good, key=lambda x: (len(repr(float(x))), abs(x - flat[k])))
    return flat.reshape(np.shape(radians))
