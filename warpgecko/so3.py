"""Host-side (numpy, float64) rotations on quaternions stored as (x, y, z, w), Hamilton product.

Mirrors the device conventions of ``warpgecko.kernels.rotations``: q maps material to spatial
components; perturbations are spatial spins, q' = exp(dtheta) q.
"""
from __future__ import annotations

import numpy as np


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a * b for arrays of quaternions (..., 4) in (x, y, z, w) order."""
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack([
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ], axis=-1)


def quat_conj(q: np.ndarray) -> np.ndarray:
    return q * np.array([-1.0, -1.0, -1.0, 1.0])


def quat_from_rotvec(r: np.ndarray) -> np.ndarray:
    """exp map of rotation vectors (..., 3) (rad)."""
    r = np.asarray(r, dtype=float)
    th = np.linalg.norm(r, axis=-1, keepdims=True)
    small = th < 1e-8
    s = np.where(small, 0.5 - th**2 / 48.0, np.sin(0.5 * th) / np.where(small, 1.0, th))
    c = np.cos(0.5 * th)
    return np.concatenate([r * s, c], axis=-1)


def rotvec_from_quat(q: np.ndarray) -> np.ndarray:
    """log map (shortest rotation vector) of unit quaternions (..., 4)."""
    q = np.where(q[..., 3:4] < 0, -q, q)
    v, w = q[..., :3], q[..., 3:4]
    s = np.linalg.norm(v, axis=-1, keepdims=True)
    ratio = np.where(s < 1e-12, 2.0 / np.maximum(w, 1e-300), 2.0 * np.arctan2(s, w) / np.where(s < 1e-12, 1.0, s))
    return v * ratio


def spin_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The spatial spin (rotation vector, rad) that takes b to a, a = exp(dtheta) b, for arrays of
    quaternions (..., 4): the perturbation convention of the module docstring."""
    return rotvec_from_quat(quat_mul(a, quat_conj(b)))


def quat_from_matrix(R: np.ndarray) -> np.ndarray:
    """Unit quaternion of a proper rotation matrix (columns = rotated basis vectors)."""
    R = np.asarray(R, dtype=float)
    tr = np.trace(R)
    if tr > 0:
        s = 2.0 * np.sqrt(tr + 1.0)
        q = [(R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s, 0.25 * s]
    else:
        i = int(np.argmax(np.diag(R)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + R[i, i] - R[j, j] - R[k, k])
        q = [0.0, 0.0, 0.0, (R[k, j] - R[j, k]) / s]
        q[i] = 0.25 * s
        q[j] = (R[j, i] + R[i, j]) / s
        q[k] = (R[k, i] + R[i, k]) / s
    q = np.array(q)
    return q / np.linalg.norm(q)


def matrix_from_quat(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of unit quaternions (..., 4)."""
    x, y, z, w = np.moveaxis(np.asarray(q, dtype=float), -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors v (..., 3) by unit quaternions q (..., 4)."""
    return np.einsum("...ij,...j->...i", matrix_from_quat(q), v)


def frame_from_axis(d3: np.ndarray, d1_hint: np.ndarray | None = None) -> np.ndarray:
    """Quaternion of the frame (d1, d2, d3) with d3 along ``d3`` and d1 the part of ``d1_hint``
    normal to it (default: whichever global axis is least parallel to d3)."""
    d3 = np.asarray(d3, dtype=float)
    d3 = d3 / np.linalg.norm(d3)
    if d1_hint is None:
        d1_hint = np.eye(3)[int(np.argmin(np.abs(d3)))]
    d1 = np.asarray(d1_hint, dtype=float) - np.dot(d1_hint, d3) * d3
    n1 = np.linalg.norm(d1)
    if n1 < 1e-9:
        raise ValueError(f"d1 hint {d1_hint!r} is parallel to the edge axis {d3!r}")
    d1 /= n1
    d2 = np.cross(d3, d1)
    return quat_from_matrix(np.column_stack([d1, d2, d3]))
