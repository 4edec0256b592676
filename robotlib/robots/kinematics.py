"""The forward model: link poses of a description's kinematic tree for given joint angles.

Vectorised over configurations: every joint value may be a scalar or an array of shape (N,),
and every pose comes back with shape (..., 4, 4). Joints that are not given stay at 0.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotlib.robots.description import Description


def axis_rotation(axis: tuple[float, float, float], angle: NDArray) -> NDArray:
    """Rotation matrices (..., 3, 3) about a unit axis by angle(s) in radians (Rodrigues)."""
    k = np.asarray(axis, dtype=float)
    k = k / np.linalg.norm(k)
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    a = np.asarray(angle, dtype=float)[..., None, None]
    return np.eye(3) + np.sin(a) * kx + (1.0 - np.cos(a)) * (kx @ kx)


class ForwardModel:
    """Link poses in the base frame, computed only along the chains that are asked for."""

    def __init__(self, description: Description) -> None:
        self.description = description
        self._by_child = {j.child: j for j in description.joints}

    def chain(self, link: str) -> list:
        """The joints from the base to `link`, base first."""
        out = []
        while link != self.description.base_link:
            joint = self._by_child[link]
            out.append(joint)
            link = joint.parent
        return out[::-1]

    def poses(self, q: Mapping[str, ArrayLike], links: Iterable[str]) -> dict[str, NDArray]:
        """4x4 poses of `links` in the base frame; ``q`` maps joint names to radians."""
        batch = np.broadcast_shapes(*(np.shape(v) for v in q.values())) if q else ()
        done: dict[str, NDArray] = {self.description.base_link: np.broadcast_to(np.eye(4),
                                                                                 (*batch, 4, 4))}
        for link in links:
            for joint in self.chain(link):
                if joint.child in done:
                    continue
                t = done[joint.parent] @ joint.origin
                if joint.type != "fixed" and joint.name in q:
                    rot = np.zeros((*batch, 4, 4))
                    rot[..., :3, :3] = axis_rotation(joint.axis,
                                                     np.broadcast_to(q[joint.name], batch))
                    rot[..., 3, 3] = 1.0
                    t = t @ rot
                done[joint.child] = t
        return {link: done[link] for link in links}
