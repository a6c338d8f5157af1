"""Articulated chains and their forward kinematics: f(Q) = base R1(q1) T1 R2(q2) T2 ... M0.

A chain is a list of joints. A revolute joint rotates by ``q`` radians about its axis,
then translates by its ``length`` along its local x axis (the link). A prismatic joint
translates by ``t`` along its axis (then by its optional fixed ``length`` along local x).
``M0`` is the ``tip`` transform (the end of the arm before any motion), ``base`` places
the whole chain in the world.

Batches come first: ``Q`` of shape ``(B, n)`` gives end points ``(B, d)`` and Jacobians
``(B, d, n)``, computed without a Python loop over ``B``.

Magnitudes are bounded by :data:`MAX_MAGNITUDE` (``1e300``): link lengths, the offsets of
``base`` and ``tip``, and joint values ``q`` (radians or lengths) beyond it are a ValueError
naming them, so that no position, frame or Jacobian overflows to inf or NaN. (An angle of
``1e300`` radians is legal but meaningless: wrap angles yourself if they grow.)

>>> import numpy as np
>>> arm = planar_chain([1.0, 1.0])
>>> arm.end_point([0.0, np.pi / 2]).round(12)
array([1., 1.])
>>> arm.jacobian([0.0, np.pi / 2]).round(12)
array([[-1., -1.],
       [ 1.,  0.]])
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field

import numpy as np

from course._validate import _short, as_finite, as_q, as_scalar, as_sequence, check_magnitude
from course.maths.transforms import unit

__all__ = ["Joint", "Chain", "planar_chain", "numerical_jacobian", "MAX_MAGNITUDE"]

#: The largest magnitude of a link length, an offset of ``base`` or ``tip``, or a joint value:
#: sums over a chain of up to a million such terms stay finite floats.
MAX_MAGNITUDE = 1e300

REVOLUTE = "revolute"
PRISMATIC = "prismatic"


def _check_limits(limits, name: str = "limits") -> tuple[float, float]:
    """``(lo, hi)`` with ``lo <= hi``; ``lo = -inf`` or ``hi = inf`` leaves that side free."""
    if limits is None:
        return (-np.inf, np.inf)
    pair = tuple(limits) if np.iterable(limits) and not isinstance(limits, str) else ()
    if len(pair) != 2 or not all(isinstance(v, numbers.Number) or np.ndim(v) == 0 for v in pair):
        raise ValueError(f"{name} must be a pair (lo, hi) or None, got {limits!r}")
    if any(np.iscomplexobj(v) for v in pair):
        raise TypeError(f"{name} must be real numbers (lo, hi), got complex values {limits!r}")
    try:
        lo, hi = (float(v) for v in pair)
    except (TypeError, ValueError, OverflowError) as exc:
        raise ValueError(f"{name} must be a pair of numbers (lo, hi) or None, got {_short(limits)}") from exc
    if np.isnan(lo) or np.isnan(hi):
        raise ValueError(f"{name} must not contain NaN, got {limits!r}")
    if lo == np.inf or hi == -np.inf:
        raise ValueError(f"{name} must have lo < inf and hi > -inf (an open side is lo = -inf or hi = inf), "
                         f"got lo={lo}, hi={hi}")
    if lo > hi:
        raise ValueError(f"{name} must have lo <= hi, got lo={lo} > hi={hi}")
    return (lo, hi)


@dataclass(frozen=True)
class Joint:
    """One joint and the link after it. Build with :meth:`revolute` or :meth:`prismatic`.

    >>> Joint.revolute(length=2.0, limits=(0, np.pi)).limits
    (0.0, 3.141592653589793)
    """

    kind: str
    axis: tuple
    length: float = 0.0
    limits: tuple = (-np.inf, np.inf)
    name: str | None = None

    def __post_init__(self):
        if not isinstance(self.kind, str) or self.kind not in (REVOLUTE, PRISMATIC):
            raise ValueError(f"kind must be 'revolute' or 'prismatic', got {_short(self.kind)}")
        axis = as_finite(self.axis, "axis", shape=(None,))
        if axis.size == 2:
            axis = np.append(axis, 0.0)  # a 2D axis lies in the plane z = 0
        if axis.size != 3:
            raise ValueError(f"axis must have 2 or 3 components, got {axis.tolist()}")
        axis = tuple(float(a) for a in unit(axis, "axis"))
        object.__setattr__(self, "axis", axis)
        object.__setattr__(self, "length", as_scalar(self.length, "length", nonnegative=True, maximum=MAX_MAGNITUDE))
        object.__setattr__(self, "limits", _check_limits(self.limits))

    @classmethod
    def revolute(cls, length=1.0, axis=(0.0, 0.0, 1.0), limits=None, name=None) -> Joint:
        """A rotation by ``q`` (radians) about ``axis``, then the link: ``length`` along local x.

        >>> Joint.revolute(0.5).axis
        (0.0, 0.0, 1.0)
        """
        return cls(REVOLUTE, axis, length, limits, name)

    @classmethod
    def prismatic(cls, axis=(1.0, 0.0, 0.0), limits=None, name=None, length=0.0) -> Joint:
        """A translation by ``t`` (a length) along ``axis``, then ``length`` along local x.

        >>> Joint.prismatic(axis=(0, 2, 0)).axis
        (0.0, 1.0, 0.0)
        """
        return cls(PRISMATIC, axis, length, limits, name)

    @property
    def is_revolute(self) -> bool:
        return self.kind == REVOLUTE


def _check_dim(dim) -> int:
    if isinstance(dim, (bool, np.bool_)) or not isinstance(dim, (int, np.integer)) or dim not in (2, 3):
        raise ValueError(f"dim must be 2 or 3, got {_short(dim)}")
    return int(dim)


def _check_transform(T, dim: int, name: str) -> np.ndarray:
    """A rigid (d+1, d+1) transform; a (d,) vector is taken as a pure translation."""
    if T is None:
        return np.eye(dim + 1)
    T = as_finite(T, name)
    if T.shape == (dim,):
        M = np.eye(dim + 1)
        M[:dim, dim] = check_magnitude(T, name, MAX_MAGNITUDE)
        return M
    if T.shape != (dim + 1, dim + 1):
        raise ValueError(
            f"{name} must be a ({dim + 1}, {dim + 1}) transform or a ({dim},) offset for a {dim}D chain, "
            f"got shape {T.shape}"
        )
    check_magnitude(T[:dim, dim], f"{name}'s offset", MAX_MAGNITUDE)
    R = T[:dim, :dim]
    if not np.allclose(R.T @ R, np.eye(dim), atol=1e-9) or np.linalg.det(R) < 0:
        raise ValueError(f"{name} must be rigid: its rotation block must be orthonormal with det +1")
    if not np.allclose(T[dim], np.eye(dim + 1)[dim]):
        raise ValueError(f"{name} must have last row {np.eye(dim + 1)[dim].tolist()}")
    return T.copy()


@dataclass(frozen=True, eq=False)
class Chain:
    """An immutable serial chain of joints in 2D or 3D.

    Parameters
    ----------
    joints : sequence of Joint
    dim : 2 or 3
    base : (d+1, d+1) array_like, optional
        World placement of the first joint. Default identity.
    tip : (d+1, d+1) or (d,) array_like, optional
        ``M0``: the end of the arm relative to the last joint's frame, after its link.

    >>> arm = Chain([Joint.revolute(1.0), Joint.prismatic(axis=(1, 0, 0))], dim=2)
    >>> arm.end_point([np.pi / 2, 0.5]).round(12)
    array([0. , 1.5])
    """

    joints: tuple
    dim: int = 2
    base: np.ndarray | None = None
    tip: np.ndarray | None = None
    _c: dict = field(init=False, repr=False)

    def __post_init__(self):
        object.__setattr__(self, "dim", _check_dim(self.dim))
        joints = as_sequence(self.joints, "joints", "a sequence of Joint")
        if not joints:
            raise ValueError("joints must contain at least one Joint")
        for i, j in enumerate(joints):
            if not isinstance(j, Joint):
                raise TypeError(f"joints[{i}] must be a Joint, got {type(j).__name__}")
        object.__setattr__(self, "joints", joints)
        d = self.dim
        object.__setattr__(self, "base", _check_transform(self.base, d, "base"))
        object.__setattr__(self, "tip", _check_transform(self.tip, d, "tip"))
        self.base.setflags(write=False)
        self.tip.setflags(write=False)
        n = len(joints)
        revolute = np.array([j.is_revolute for j in joints])
        axes = np.array([j.axis for j in joints])
        c = {"revolute": revolute, "lengths": np.array([j.length for j in joints])}
        if d == 2:
            sign = np.ones(n)
            ax, ay = np.zeros(n), np.zeros(n)  # in-plane axes of the prismatic joints (0 for revolute)
            for i, j in enumerate(joints):
                a = np.array(j.axis)
                if j.is_revolute:
                    if abs(abs(a[2]) - 1.0) > 1e-12:
                        raise ValueError(
                            f"joints[{i}]: a revolute joint of a 2D chain must rotate about z, got axis {j.axis}"
                        )
                    sign[i] = np.sign(a[2])
                else:
                    if abs(a[2]) > 1e-12:
                        raise ValueError(
                            f"joints[{i}]: a prismatic joint of a 2D chain needs an axis in the plane, got {j.axis}"
                        )
                    ax[i], ay[i] = a[0], a[1]
            c["sign"] = np.where(revolute, sign, 0.0)
            c["ax"], c["ay"] = ax, ay
            c["prismatic"] = (~revolute).astype(float)
            c["base_angle"] = float(np.arctan2(self.base[1, 0], self.base[0, 0]))
            c["bx"], c["by"] = float(self.base[0, 2]), float(self.base[1, 2])
            c["base_xy"] = np.array([c["bx"], c["by"]])
            c["tip_angle"] = float(np.arctan2(self.tip[1, 0], self.tip[0, 0]))
            c["tx"], c["ty"] = float(self.tip[0, 2]), float(self.tip[1, 2])
            c["has_tip"] = c["tx"] != 0.0 or c["ty"] != 0.0
            c["all_revolute"] = bool(revolute.all())
            # the common planar arm: revolute joints about +z only, so theta = base_angle + cumsum(q)
            c["plain"] = c["all_revolute"] and bool(np.all(sign == 1.0))
        c["axes"] = axes
        limits = np.array([j.limits for j in joints], dtype=float)
        c["limits"] = limits
        for key in ("axes", "limits", "sign"):
            if key in c:
                c[key].setflags(write=False)
        c["lo"], c["hi"] = limits.T  # read-only views
        c["has_limits"] = bool(np.isfinite(limits).any())
        c["size"] = float(c["lengths"].sum() + np.linalg.norm(self.tip[:d, d]) + np.linalg.norm(self.base[:d, d]))
        object.__setattr__(self, "_c", c)

    # -- description --------------------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of joints (length of ``q``)."""
        return len(self.joints)

    @property
    def limits(self) -> np.ndarray:
        """``(n, 2)`` array of ``(lo, hi)``; unlimited joints have ``(-inf, inf)``."""
        return self._c["limits"]

    @property
    def lengths(self) -> np.ndarray:
        """``(n,)`` fixed link lengths."""
        return self._c["lengths"].copy()

    @property
    def names(self) -> list[str]:
        """Joint names, ``q1``, ``q2``, ... (or ``t1`` for prismatic) where none was given."""
        return [j.name or f"{'q' if j.is_revolute else 't'}{i + 1}" for i, j in enumerate(self.joints)]

    @property
    def revolute(self) -> np.ndarray:
        """``(n,)`` bool mask of the revolute joints."""
        return self._c["revolute"].copy()

    @property
    def axes(self) -> np.ndarray:
        """``(n, 3)`` unit axes of the joints, each in its joint's own frame (read-only).

        >>> planar_chain([1, 1]).axes.tolist()
        [[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]]
        """
        return self._c["axes"]

    @property
    def signs(self) -> np.ndarray:
        """2D chains: ``(n,)`` +1 for a revolute joint about +z, -1 about -z, 0 for a prismatic joint (read-only).

        A revolute joint turns the links after it by ``signs[i] * q[i]``.
        """
        if self.dim != 2:
            raise ValueError("signs are for 2D chains; a 3D joint turns about its axis (see axes)")
        return self._c["sign"]

    @property
    def base_angle(self) -> float:
        """2D chains: the orientation of the base frame, in radians.

        >>> planar_chain([1.0], base=[[0, -1, 0], [1, 0, 0], [0, 0, 1]]).base_angle
        1.5707963267948966
        """
        if self.dim != 2:
            raise ValueError("base_angle is for 2D chains; use base[:3, :3] in 3D")
        return self._c["base_angle"]

    @property
    def all_revolute(self) -> bool:
        """True when every joint is revolute."""
        return bool(self._c["revolute"].all())

    @property
    def has_limits(self) -> bool:
        """True when some joint has a finite limit."""
        return self._c["has_limits"]

    @property
    def reach(self) -> float:
        """Upper bound on the distance from base to end: sum of link lengths (revolute-only chains)."""
        return float(self._c["lengths"].sum() + np.linalg.norm(self.tip[: self.dim, self.dim]))

    @property
    def size(self) -> float:
        """The chain's size: its link lengths plus the lengths of the tip and base offsets (a length).

        >>> planar_chain([1.0, 2.0], base=[3.0, 4.0]).size
        8.0
        """
        return self._c["size"]

    def __repr__(self) -> str:
        kinds = "".join("R" if j.is_revolute else "P" for j in self.joints)
        return f"Chain({self.dim}D, {self.n} joints {kinds}, lengths={self._c['lengths'].round(4).tolist()})"

    def with_limits(self, limits) -> Chain:
        """A copy of this chain with new joint limits ``(n, 2)`` (rows may be None).

        >>> planar_chain([1, 1]).with_limits([(0, 1), None]).limits[0].tolist()
        [0.0, 1.0]
        """
        rows = _limit_rows(limits, self.n)
        joints = [
            Joint(j.kind, j.axis, j.length, rows[i], j.name) for i, j in enumerate(self.joints)
        ]
        return Chain(joints, dim=self.dim, base=self.base, tip=self.tip)

    def within_limits(self, q, *, tol: float = 0.0) -> bool | np.ndarray:
        """True where every joint of ``q`` (or of each row of ``Q``) lies in its limits (``tol >= 0`` of slack)."""
        q = as_q(q, self.n)
        if not (type(tol) is float and 0.0 <= tol < math.inf):
            tol = as_scalar(tol, "tol", nonnegative=True)
        lo, hi = self.limits[:, 0], self.limits[:, 1]
        return np.all((q >= lo - tol) & (q <= hi + tol), axis=-1)

    # -- kinematics core ------------------------------------------------------------------
    def _q(self, q) -> np.ndarray:
        """``as_q`` with a fast path for float arrays of the right shape (never copied, never written)."""
        if type(q) is np.ndarray and q.dtype == np.float64 and 1 <= q.ndim <= 2 and q.shape[-1] == self.n:
            # |q_i| <= sqrt(q . q) < 1.4e154 when the dot product is finite; a batch is checked entry by entry
            small = math.isfinite(q.dot(q)) if q.ndim == 1 else \
                -MAX_MAGNITUDE <= np.minimum.reduce(q, axis=None) and np.maximum.reduce(q, axis=None) <= MAX_MAGNITUDE
            if small:
                return q
        return check_magnitude(as_q(q, self.n), "q", MAX_MAGNITUDE)  # converts, or raises naming q

    def _planar_steps(self, q, keep_theta: bool = False):
        """The world steps of the links of a 2D chain, and the tip's offset, batch-first.

        Returns ``theta, co, si, sx, sy, tx, ty``: ``theta[k]`` (…, n) is the orientation of
        link ``k`` (after joint ``k``; None unless ``keep_theta``), ``co, si`` its cosine and
        sine (None for an all-revolute chain, whose steps consume them), joint ``k + 1`` sits
        at ``base + sum(step[:k + 1])`` and the end point at ``base + sum(step) + (tx, ty)``.
        Temporaries are reused in place: the batched cost is mostly the 2n sines and cosines.
        """
        c = self._c
        theta = np.add.accumulate(q if c["plain"] else q * c["sign"], axis=-1)
        if c["base_angle"] != 0.0:
            theta += c["base_angle"]
        co = np.cos(theta)
        si = np.sin(theta) if keep_theta else np.sin(theta, out=theta)
        if not keep_theta:
            theta = None
        tx, ty = self._planar_tip(co, si)
        L = c["lengths"]
        if c["all_revolute"]:
            co *= L
            si *= L
            return theta, None, None, co, si, tx, ty
        t = q * c["prismatic"]
        u, v = L + t * c["ax"], t * c["ay"]  # the step in the link's frame
        return theta, co, si, co * u - si * v, si * u + co * v, tx, ty

    def _planar_tip(self, co, si):
        """World offset of the end point (M0) from the end of the last link."""
        c = self._c
        if not c["has_tip"]:
            return 0.0, 0.0
        cl, sl = co[..., -1], si[..., -1]
        return cl * c["tx"] - sl * c["ty"], sl * c["tx"] + cl * c["ty"]

    def _planar_positions(self, sx, sy):
        """Joint positions (…, n+1) relative to the base position, last = end of the last link."""
        shape = sx.shape[:-1] + (self.n + 1,)
        px, py = np.zeros(shape), np.zeros(shape)
        np.add.accumulate(sx, axis=-1, out=px[..., 1:])
        np.add.accumulate(sy, axis=-1, out=py[..., 1:])
        return px, py

    def _spatial(self, q):
        """Rotations (…, n+1, 3, 3) and positions (…, n+1, 3) of every frame of a 3D chain."""
        if q.ndim == 1:
            return self._spatial_one(q)
        c = self._c
        batch = q.shape[:-1]
        R = np.empty(batch + (self.n + 1, 3, 3))
        p = np.empty(batch + (self.n + 1, 3))
        Rk = np.broadcast_to(self.base[:3, :3], batch + (3, 3))
        pk = np.broadcast_to(self.base[:3, 3], batch + (3,))
        local = self._rodrigues(q)
        for k, j in enumerate(self.joints):
            R[..., k, :, :] = Rk
            p[..., k, :] = pk
            if j.is_revolute:
                Rk = Rk @ local[..., k, :, :]
                pk = pk + Rk[..., :, 0] * j.length
            else:
                step = q[..., k, None] * c["axes"][k] + np.array([j.length, 0.0, 0.0])
                pk = pk + np.einsum("...ij,...j->...i", Rk, step)
        R[..., self.n, :, :] = Rk
        p[..., self.n, :] = pk
        return R, p

    def _rodrigues(self, q):
        """Each joint's rotation (…, n, 3, 3) as if revolute: ``c I + s K + (1 - c) a a^T``, every joint at once.

        Entry by entry, with the same products as one joint at a time (the bits do not depend on the
        batch size); the entries of prismatic joints are computed and not used.
        """
        sn, cs = np.sin(q), np.cos(q)
        v = 1.0 - cs
        ax, ay, az = self._c["axes"].T
        local = np.empty(q.shape + (3, 3))
        local[..., 0, 0] = cs + ax * ax * v
        local[..., 0, 1] = ax * ay * v - az * sn
        local[..., 0, 2] = ax * az * v + ay * sn
        local[..., 1, 0] = ay * ax * v + az * sn
        local[..., 1, 1] = cs + ay * ay * v
        local[..., 1, 2] = ay * az * v - ax * sn
        local[..., 2, 0] = az * ax * v - ay * sn
        local[..., 2, 1] = az * ay * v + ax * sn
        local[..., 2, 2] = cs + az * az * v
        return local

    def _spatial_one(self, q):
        """:meth:`_spatial` for one configuration: the same products, each joint's rotation
        (Rodrigues: ``c I + s K + (1 - c) a a^T``) built from Python floats in one step."""
        n = self.n
        R = np.empty((n + 1, 3, 3))
        p = np.empty((n + 1, 3))
        Rk, pk = self.base[:3, :3], self.base[:3, 3]
        for k, (j, x) in enumerate(zip(self.joints, q.tolist(), strict=True)):
            R[k] = Rk
            p[k] = pk
            ax, ay, az = j.axis
            if j.is_revolute:
                s, c = math.sin(x), math.cos(x)
                v = 1.0 - c
                Rk = Rk @ np.array(
                    [
                        [c + ax * ax * v, ax * ay * v - az * s, ax * az * v + ay * s],
                        [ay * ax * v + az * s, c + ay * ay * v, ay * az * v - ax * s],
                        [az * ax * v - ay * s, az * ay * v + ax * s, c + az * az * v],
                    ]
                )
                pk = pk + Rk[:, 0] * j.length
            else:
                pk = pk + Rk @ np.array([x * ax + j.length, x * ay, x * az])
        R[n] = Rk
        p[n] = pk
        return R, p

    def _end_spatial(self, R, p):
        return p[..., -1, :] + R[..., -1, :, :] @ self.tip[:3, 3]

    # -- public kinematics ----------------------------------------------------------------
    def frames(self, q) -> np.ndarray:
        """World frame of every joint (before its own motion), base first, end (with M0) last.

        Returns ``(n+1, d+1, d+1)`` (or ``(B, n+1, d+1, d+1)`` for a batch ``Q``).

        >>> planar_chain([1, 2]).frames([0, 0])[:, :2, 2]
        array([[0., 0.],
               [1., 0.],
               [3., 0.]])
        """
        q = self._q(q)
        d = self.dim
        out = np.zeros(q.shape[:-1] + (self.n + 1, d + 1, d + 1))
        out[..., d, d] = 1.0
        if d == 2:
            theta, _, _, sx, sy, tx, ty = self._planar_steps(q, keep_theta=True)
            px, py = self._planar_positions(sx, sy)
            px[..., -1] += tx
            py[..., -1] += ty
            angles = np.empty(q.shape[:-1] + (self.n + 1,))
            angles[..., 0] = self._c["base_angle"]
            angles[..., 1:] = theta
            angles[..., -1] += self._c["tip_angle"]
            ca, sa = np.cos(angles), np.sin(angles)
            out[..., 0, 0], out[..., 0, 1], out[..., 1, 0], out[..., 1, 1] = ca, -sa, sa, ca
            out[..., 0, 2], out[..., 1, 2] = px + self._c["bx"], py + self._c["by"]
        else:
            R, p = self._spatial(q)
            out[..., :3, :3] = R
            out[..., :3, 3] = p
            out[..., -1, :, :] = out[..., -1, :, :] @ self.tip
        return out

    def joint_positions(self, q) -> np.ndarray:
        """Position of every joint and, last, of the end point: ``(n+1, d)`` (batched ``(B, n+1, d)``).

        >>> planar_chain([1, 1]).joint_positions([np.pi / 2, 0]).round(12)
        array([[0., 0.],
               [0., 1.],
               [0., 2.]])
        """
        q = self._q(q)
        if self.dim == 2:
            _, _, _, sx, sy, tx, ty = self._planar_steps(q)
            px, py = self._planar_positions(sx, sy)
            out = np.empty(q.shape[:-1] + (self.n + 1, 2))
            out[..., 0] = px + self._c["bx"]
            out[..., 1] = py + self._c["by"]
            out[..., -1, 0] += tx
            out[..., -1, 1] += ty
            return out
        R, p = self._spatial(q)
        p[..., -1, :] = self._end_spatial(R, p)
        return p

    def end_point(self, q) -> np.ndarray:
        """f(Q): the end point ``(d,)``, or ``(B, d)`` for a batch.

        >>> planar_chain([1, 1]).end_point([[0, 0], [np.pi, 0]]).round(12)
        array([[ 2.,  0.],
               [-2.,  0.]])
        """
        q = self._q(q)
        if self.dim == 2:
            c = self._c
            if c["all_revolute"] and not c["has_tip"]:
                # sum_k l_k (cos theta_k, sin theta_k) as two matrix-vector products
                theta = np.add.accumulate(q if c["plain"] else q * c["sign"], axis=-1)
                if c["base_angle"] != 0.0:
                    theta += c["base_angle"]
                L = c["lengths"]
                return _xy(_dot_last(np.cos(theta), L) + c["bx"], _dot_last(np.sin(theta, out=theta), L) + c["by"])
            _, _, _, sx, sy, tx, ty = self._planar_steps(q)
            ex = np.add.reduce(sx, axis=-1) + (c["bx"] + tx)
            ey = np.add.reduce(sy, axis=-1) + (c["by"] + ty)
            return _xy(ex, ey)
        return self._end_spatial(*self._spatial(q))

    def end_angle(self, q):
        """Orientation of the end frame of a 2D chain, in radians (not wrapped).

        >>> float(planar_chain([1, 1]).end_angle([0.5, 0.25]))
        0.75
        """
        if self.dim != 2:
            raise ValueError("end_angle is for 2D chains; use frames(q)[-1][:3, :3] in 3D")
        q = self._q(q)
        return self._c["base_angle"] + np.add.reduce(q * self._c["sign"], axis=-1) + self._c["tip_angle"]

    def _plain_end_and_jacobian(self, q):
        """:meth:`_jacobian_columns` of the end of a plain planar chain (revolute, signs +1), one pose or a batch.

        The kernel of every solve's iteration: the steps are written straight into ``J`` as
        reversed cumulative sums (no branch, no copy), so one pose and its row of a batch
        go through the same operations and give the same bits.
        """
        c = self._c
        theta = np.add.accumulate(q, axis=-1)
        if c["base_angle"] != 0.0:
            theta += c["base_angle"]
        co = np.cos(theta)
        si = np.sin(theta, out=theta)
        tx, ty = self._planar_tip(co, si) if c["has_tip"] else (0.0, 0.0)
        co *= c["lengths"]
        si *= c["lengths"]
        J = np.empty(q.shape[:-1] + (2, q.shape[-1]))
        rx, ry = J[..., 1, :], J[..., 0, :]  # end - p_i = the steps from link i on (plus the tip)
        np.add.accumulate(co[..., ::-1], axis=-1, out=rx[..., ::-1])
        np.add.accumulate(si[..., ::-1], axis=-1, out=ry[..., ::-1])
        if c["has_tip"]:
            rx += np.asarray(tx)[..., None]
            ry += np.asarray(ty)[..., None]
        point = J[..., ::-1, 0] + c["base_xy"]  # (rx[0], ry[0]) + the base, before ry is negated
        np.subtract(0.0, ry, out=ry)  # the revolute column (-ry, rx); "0.0 - y" never prints -0
        return point, J

    def _jacobian_columns(self, q, i_link=None, s=1.0):
        """Point (…, d) and its position Jacobian (…, d, n), for the end or a point of a link."""
        c = self._c
        n = self.n
        if self.dim == 2:
            if i_link is None and c["plain"]:
                return self._plain_end_and_jacobian(q)
            _, co, si, sx, sy, tx, ty = self._planar_steps(q)
            J = np.empty(q.shape[:-1] + (2, n))
            if i_link is None:
                # end - p_i = sum of the steps from link i on, plus the tip: reversed cumulative sums
                rx = np.add.accumulate(sx[..., ::-1], axis=-1)[..., ::-1]
                ry = np.add.accumulate(sy[..., ::-1], axis=-1)[..., ::-1]
                if c["has_tip"]:
                    rx += np.asarray(tx)[..., None]
                    ry += np.asarray(ty)[..., None]
                point = _xy(rx[..., 0] + c["bx"], ry[..., 0] + c["by"])
            else:
                px, py = self._planar_positions(sx, sy)
                last = i_link == n - 1
                xr = px[..., i_link] + s * (sx[..., i_link] + (tx if last else 0.0))
                yr = py[..., i_link] + s * (sy[..., i_link] + (ty if last else 0.0))
                rx = np.asarray(xr)[..., None] - px[..., :n]
                ry = np.asarray(yr)[..., None] - py[..., :n]
                point = _xy(xr + c["bx"], yr + c["by"])
            # revolute column: sign * z x (p - p_i) = sign * (-ry, rx); "0.0 - x" and "+ 0.0" avoid printing -0.
            if c["plain"]:
                np.subtract(0.0, ry, out=J[..., 0, :])
                J[..., 1, :] = rx
            else:
                sign = c["sign"]
                J[..., 0, :] = 0.0 - ry * sign
                J[..., 1, :] = rx * sign + 0.0
                if not c["all_revolute"]:
                    pri = ~c["revolute"]
                    ax, ay = c["ax"][pri], c["ay"][pri]
                    cp, sp = co[..., pri], si[..., pri]
                    J[..., 0, pri] = cp * ax - sp * ay
                    J[..., 1, pri] = sp * ax + cp * ay
            if i_link is not None:
                if not c["revolute"][i_link]:
                    J[..., i_link] *= s
                J[..., i_link + 1 :] = 0.0
            return point, J
        R, p = self._spatial(q)
        end = self._end_spatial(R, p)
        if i_link is not None:
            nxt = p[..., i_link + 1, :] if i_link < n - 1 else end
            end = (1.0 - s) * p[..., i_link, :] + s * nxt
        w = np.einsum("...nij,nj->...ni", R[..., :n, :, :], c["axes"])
        rev = _cross3(w, end[..., None, :] - p[..., :n, :])
        cols = np.where(c["revolute"][:, None], rev, w)
        if i_link is not None:
            if not c["revolute"][i_link]:
                cols[..., i_link, :] *= s
            cols[..., i_link + 1 :, :] = 0.0
        return end, np.swapaxes(cols, -1, -2)

    def jacobian(self, q) -> np.ndarray:
        """Position Jacobian of the end point in world coordinates: ``(d, n)`` (batched ``(B, d, n)``).

        Revolute column ``i``: ``axis_i x (p_end - p_i)``; prismatic column: ``axis_i``,
        both in world coordinates, per radian and per unit length.

        >>> planar_chain([1.0]).jacobian([0.0])
        array([[0.],
               [1.]])
        """
        return self._jacobian_columns(self._q(q))[1]

    def end_point_and_jacobian(self, q):
        """``(end_point(q), jacobian(q))`` computed together, for solvers.

        >>> p, J = planar_chain([1.0]).end_point_and_jacobian([0.0])
        >>> p.tolist(), J.shape
        ([1.0, 0.0], (2, 1))
        """
        return self._jacobian_columns(self._q(q))

    def angular_jacobian(self, q) -> np.ndarray:
        """Jacobian of the end orientation: ``(1, n)`` in 2D (radians per unit), ``(3, n)`` in 3D.

        >>> planar_chain([1, 1]).angular_jacobian([0, 0])
        array([[1., 1.]])
        """
        q = self._q(q)
        c = self._c
        if self.dim == 2:
            return np.broadcast_to(c["sign"], q.shape[:-1] + (1, self.n)).copy()
        R, _ = self._spatial(q)
        w = np.einsum("...nij,nj->...ni", R[..., : self.n, :, :], c["axes"])
        w = np.where(c["revolute"][:, None], w, 0.0)
        return np.swapaxes(w, -1, -2)

    def _check_link(self, i, s):
        if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or not 0 <= i < self.n:
            raise ValueError(f"i must be a link index in 0..{self.n - 1}, got {i!r}")
        s = as_scalar(s, "s")
        if not 0.0 <= s <= 1.0:
            raise ValueError(f"s must be a fraction of the link in [0, 1], got {s}")
        return int(i), s

    def point_on_link(self, q, i, s) -> np.ndarray:
        """The point at fraction ``s`` of link ``i`` (from joint ``i`` to the next joint or end).

        >>> planar_chain([2, 2]).point_on_link([0, 0], 1, 0.5)
        array([3., 0.])
        """
        i, s = self._check_link(i, s)
        return self._jacobian_columns(self._q(q), i, s)[0]

    def jacobian_at(self, q, i, s) -> np.ndarray:
        """Jacobian ``(d, n)`` of :meth:`point_on_link`; columns after joint ``i`` are zero.

        >>> planar_chain([2, 2]).jacobian_at([0, 0], 0, 0.5)
        array([[0., 0.],
               [1., 0.]])
        """
        i, s = self._check_link(i, s)
        return self._jacobian_columns(self._q(q), i, s)[1]

    def point_and_jacobian_at(self, q, i, s):
        """``(point_on_link(q, i, s), jacobian_at(q, i, s))`` computed together."""
        i, s = self._check_link(i, s)
        return self._jacobian_columns(self._q(q), i, s)


def _as_chain(chain, name: str = "chain", *, dim: int | None = None) -> Chain:
    """``chain`` if it is a :class:`Chain` (of dimension ``dim``, if given); else an error naming ``name``."""
    if not isinstance(chain, Chain):
        raise TypeError(f"{name} must be a course.Chain, got {type(chain).__name__}")
    if dim is not None and chain.dim != dim:
        raise ValueError(f"{name} must be a {dim}D chain here, got a {chain.dim}D chain")
    return chain


def _dot_last(A, v):
    """``A @ v`` over the last axis; einsum's single-threaded loop for batches (no BLAS threads)."""
    return A @ v if A.ndim == 1 else np.einsum("...n,n->...", A, v)


def _cross3(a, b):
    """``np.cross(a, b)`` for (…, 3) arrays, with the same products (same bits) and without its axis handling."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out[..., 0] = a1 * b2 - a2 * b1
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out


def _xy(x, y) -> np.ndarray:
    """Stack coordinates into points: two scalars -> (2,), two (B,) arrays -> (B, 2)."""
    if np.ndim(x) == 0:
        return np.array([x, y], dtype=float)
    out = np.empty(np.shape(x) + (2,))
    out[..., 0], out[..., 1] = x, y
    return out


def _limit_rows(limits, n: int):
    if limits is None:
        return [(-np.inf, np.inf)] * n
    if isinstance(limits, (str, bytes, dict)) or not np.iterable(limits):
        raise ValueError(f"limits must be None, one (lo, hi) pair or one pair per joint ({n}), got {_short(limits)}")
    rows = list(limits)
    if len(rows) == 2 and all(np.ndim(v) == 0 and v is not None for v in rows):
        rows = [tuple(rows)] * n  # one (lo, hi) pair for every joint (rows would be pairs or None)
    if len(rows) != n:
        raise ValueError(f"limits must have one (lo, hi) row per joint ({n}), got {len(rows)} rows")
    return [_check_limits(r, f"limits[{i}]") for i, r in enumerate(rows)]


def planar_chain(lengths, limits=None, *, base=None, tip=None) -> Chain:
    """A 2D chain of revolute joints about z with the given link lengths.

    ``limits`` is None, one ``(lo, hi)`` pair for all joints, or one row per joint (a row may be None).

    >>> planar_chain([1, 0.5], limits=[(-1, 1), (0, np.pi)]).limits.tolist()
    [[-1.0, 1.0], [0.0, 3.141592653589793]]
    """
    lengths = check_magnitude(as_finite(lengths, "lengths", shape=(None,)), "lengths", MAX_MAGNITUDE)
    if lengths.size == 0:
        raise ValueError("lengths must contain at least one link length")
    if np.any(lengths <= 0):
        raise ValueError(f"lengths must all be > 0, got {lengths.tolist()}")
    rows = _limit_rows(limits, lengths.size)
    joints = [Joint.revolute(float(l_), limits=rows[i]) for i, l_ in enumerate(lengths)]
    return Chain(joints, dim=2, base=base, tip=tip)


def numerical_jacobian(f, q, h: float = 1e-6) -> np.ndarray:
    """Central-difference Jacobian ``(d, n)`` of ``f`` at ``q``: column j = (f(q+h e_j) - f(q-h e_j)) / 2h.

    >>> arm = planar_chain([1, 1])
    >>> np.allclose(numerical_jacobian(arm.end_point, [0.3, 0.4]), arm.jacobian([0.3, 0.4]))
    True
    """
    if not callable(f):
        raise TypeError(f"f must be a function of q, got {_short(f)}")
    q = as_finite(q, "q", shape=(None,))
    if q.size == 0:
        raise ValueError("q must have at least one entry")
    h = as_scalar(h, "h", positive=True)
    cols = []
    for j in range(q.size):
        dq = np.zeros_like(q)
        dq[j] = h
        cols.append((as_finite(f(q + dq), "f(q + h e_j)") - as_finite(f(q - dq), "f(q - h e_j)")) / (2 * h))
    J = np.stack(cols, axis=-1)
    if not np.isfinite(J).all():
        raise ValueError(f"the differences of f at q={q.tolist()} with h={h:g} overflow float64: use a smaller q or h")
    return J
