"""Quaternion helpers, vectorised over leading axes.

Convention: scalar-last unit quaternions ``(x, y, z, w)`` (as in ROS messages),
rotating body-frame vectors into the world frame.
"""

from __future__ import annotations

import numpy as np

IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])


def multiply(q: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Hamilton product q * r (broadcasting)."""
    q = np.asarray(q, dtype=float)
    r = np.asarray(r, dtype=float)
    x1, y1, z1, w1 = np.moveaxis(q, -1, 0)
    x2, y2, z2, w2 = np.moveaxis(r, -1, 0)
    return np.stack([
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
    ], axis=-1)


def conjugate(q: np.ndarray) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    return np.concatenate([-q[..., :3], q[..., 3:]], axis=-1)


def from_axis_angle(axis: np.ndarray, angle: np.ndarray | float) -> np.ndarray:
    """Quaternions for rotations of ``angle`` (shape (N,)) about a unit ``axis`` (3,)."""
    half = 0.5 * np.asarray(angle, dtype=float)[..., None]
    return np.concatenate([np.sin(half) * np.asarray(axis, dtype=float), np.cos(half)], axis=-1)


def relative_rotation(q0: np.ndarray, q1: np.ndarray) -> tuple[np.ndarray, float]:
    """Body-frame unit axis and angle (in [0, pi]) taking q0 to q1 along the shortest path."""
    d = multiply(conjugate(q0), q1)
    if d[3] < 0:
        d = -d
    s = float(np.linalg.norm(d[:3]))
    angle = 2.0 * float(np.arctan2(s, d[3]))
    axis = d[:3] / s if s > 1e-12 else np.array([1.0, 0.0, 0.0])
    return axis, angle


def rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vector(s) v by quaternion(s) q."""
    q = np.asarray(q, dtype=float)
    u, w = q[..., :3], q[..., 3:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def from_matrix(m: np.ndarray) -> np.ndarray:
    """Quaternion of a proper rotation matrix (Shepperd's method, numerically stable)."""
    m = np.asarray(m, dtype=float)
    trace = np.trace(m)
    if trace > 0:
        s = 2.0 * np.sqrt(trace + 1.0)
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s]
    else:
        i = int(np.argmax(np.diag(m)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + m[i, i] - m[j, j] - m[k, k])
        q = [0.0, 0.0, 0.0, (m[k, j] - m[j, k]) / s]
        q[i] = 0.25 * s
        q[j] = (m[j, i] + m[i, j]) / s
        q[k] = (m[k, i] + m[i, k]) / s
    quat = np.array(q)
    unit: np.ndarray = quat / np.linalg.norm(quat)
    return unit


def face_forward(direction: np.ndarray) -> np.ndarray:
    """Attitude whose body +x points along ``direction``, as Astrobee's face-forward planner picks it.

    The free roll is chosen so body +y lies in the world x-y plane and body +z
    has a non-negative world z component; for motion along world z, body +y
    is kept in the world y-z plane with a non-negative world y component.
    """
    forward = np.asarray(direction, dtype=float)
    forward = forward / np.linalg.norm(forward)
    world_z = np.array([0.0, 0.0, 1.0])
    if abs(float(world_z @ forward)) < 1.0 - 1e-9:
        right = np.cross(world_z, forward)
        down = np.cross(forward, right)
        if down[2] < 0:
            right = -right
            down = np.cross(forward, right)
    else:
        down = np.cross(forward, np.array([0.0, 1.0, 0.0]))
        right = np.cross(down, forward)
        if right[1] < 0:
            down = -down
            right = np.cross(down, forward)
    matrix = np.column_stack([forward, right / np.linalg.norm(right), down / np.linalg.norm(down)])
    return from_matrix(matrix)


def yaw(q: np.ndarray) -> np.ndarray:
    """Heading about world z (rad) of quaternion(s) q."""
    q = np.asarray(q, dtype=float)
    x, y, z, w = np.moveaxis(q, -1, 0)
    heading: np.ndarray = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return heading
