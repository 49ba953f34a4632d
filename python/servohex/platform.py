"""The kinematics of a platform: inverse and forward kinematics, Jacobians, workspace checks.

Conventions (as everywhere in servohex): SI units; inertial frame R at the base centre, z up;
table frame L0 at the reference point P0. A pose is p0 = (x, y, z, phi, theta, psi) with
Bryant angles, A_RL0 = Rx(phi) Ry(theta) Rz(psi); a velocity is v0 = (r_dot in R, omega in
L0), as in Hahn (2b). Leg i's actuator displacement z_i is measured from its chamber-I end
stop, 0 <= z_i <= stroke.

Every method takes one pose, shape (6,), or a batch, shape (B, 6), and returns results with
the same leading axis.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from .config import Config

__all__ = ["Platform"]

Array = NDArray[np.float64]


class Platform:
    """The immutable model of a platform built from a :class:`Config`: joint layout, leg
    lengths, stroke and the mass properties of the table and of each leg's bodies.

    ``forward_kinematics`` remembers its last solution and starts the next solve from it
    (when no ``guess`` is given), as a controller would from sample to sample; nothing else
    is stateful.
    """

    __slots__ = ("_config", "_inner", "_last_pose")

    def __init__(self, config: Config) -> None:
        if not isinstance(config, Config):
            raise TypeError(f"Platform(config) needs a servohex.Config, got {type(config).__name__}")
        self._config = config
        self._inner = _core.Platform(config._inner)
        self._last_pose: Array | None = None

    @property
    def config(self) -> Config:
        """The parameter set this platform was built from."""
        return self._config

    @property
    def n_legs(self) -> int:
        """Number of legs n."""
        return self._inner.n_legs

    @property
    def stroke(self) -> float:
        """Actuator stroke (m): 0 <= z_i <= stroke."""
        return self._inner.stroke

    @property
    def length_at_zero(self) -> float:
        """Leg length, base joint centre to table joint centre, at z = 0 (m)."""
        return self._inner.length_at_zero

    @property
    def home_pose(self) -> Array:
        """Home pose p0, shape (6,)."""
        return self._inner.home_pose

    def inverse_kinematics(self, pose: ArrayLike) -> Array:
        """Actuator displacements z = t_t(p0) (Hahn 3a).

        Args:
            pose: p0, shape (6,) or (B, 6).

        Returns:
            z (m), shape (n,) or (B, n). Stroke limits are not enforced here; see
            :meth:`check_pose`.

        Raises:
            PoseError: a leg of zero length (base and table joint coincide).
        """
        p, batched = _batch(pose, 6, "pose")
        return _unbatch(self._inner.inverse_kinematics(p), batched)

    def jacobian(self, pose: ArrayLike) -> Array:
        """The Jacobian J_t6 with z_dot = J_t6 v0 (Hahn 3a).

        Args:
            pose: p0, shape (6,) or (B, 6).

        Returns:
            J_t6, shape (n, 6) or (B, n, 6); row i is (u_i, a_i x A_L0R u_i) with u_i the
            unit leg vector in R and a_i the table joint in L0.
        """
        p, batched = _batch(pose, 6, "pose")
        return _unbatch(self._inner.jacobian(p), batched)

    def jacobian_dot_v(self, pose: ArrayLike, vel: ArrayLike) -> Array:
        """The velocity-product term J_t6_dot v0 of z_ddot = J_t6 v0_dot + J_t6_dot v0.

        Args:
            pose: p0, shape (6,) or (B, 6).
            vel: v0 = (r_dot in R, omega in L0), same shape as ``pose``.

        Returns:
            shape (n,) or (B, n), in m/s².
        """
        p, batched = _batch(pose, 6, "pose")
        v, _ = _batch(vel, 6, "vel")
        return _unbatch(self._inner.jacobian_dot_v(p, v), batched)

    def forward_kinematics(
        self,
        z: ArrayLike,
        guess: ArrayLike | None = None,
        *,
        tolerance: float = 1e-12,
        max_iterations: int = 50,
        stroke_tolerance: float = 1e-9,
    ) -> Array:
        """The pose p0 with t_t(p0) = z, by damped Newton (Hahn 3b).

        Args:
            z: actuator displacements (m), shape (n,) or (B, n). A batch is solved row by
                row, each row starting from the previous row's solution (a trajectory).
            guess: starting pose, shape (6,). Default: this platform's last solution, else
                the home pose.
            tolerance: converged when max_i |t_t,i(p0) - z_i| < tolerance (m).
            max_iterations: iteration cap per solve.
            stroke_tolerance: z may lie this far outside [0, stroke] (m).

        Returns:
            p0, shape (6,) or (B, 6).

        Raises:
            ForwardKinematicsError: z outside the stroke, no convergence (the message names
                the residual), or convergence to another assembly mode.
        """
        zz, batched = _batch(z, self.n_legs, "z")
        if guess is None:
            start = self._last_pose if self._last_pose is not None else self.home_pose
        else:
            start = _vector(guess, 6, "guess")
        poses, _, _ = self._inner.forward_kinematics(
            zz,
            start,
            tolerance=float(tolerance),
            max_iterations=int(max_iterations),
            stroke_tolerance=float(stroke_tolerance),
        )
        if len(poses):
            self._last_pose = poses[-1].copy()
        return _unbatch(poses, batched)

    def check_pose(self, pose: ArrayLike) -> dict[str, Any]:
        """Stroke margins and the conditioning of J_t6 at a pose.

        The condition measure uses J_t6 with its rotational columns scaled by the mean
        distance of the table joints from P0, so that it is dimensionless.

        Args:
            pose: p0, shape (6,) or (B, 6).

        Returns:
            A dict; for a batch each entry gains the leading axis B (``violations`` becomes
            a list of B lists):

            - ``z``: leg displacements (m), shape (n,);
            - ``stroke_margin``: min(z_i, stroke - z_i) per leg (m), negative outside;
            - ``min_margin``: smallest stroke margin (m);
            - ``condition``: condition number of the scaled J_t6 (inf when singular);
            - ``singularity_margin``: its smallest singular value (0 when singular);
            - ``violations``: one dict per leg outside its stroke, with ``leg`` (0-based),
              ``z`` (m), ``amount`` beyond the limit (m) and ``limit`` (``"z = 0"`` or
              ``"z = stroke"``).

        Raises:
            PoseError: a degenerate pose (Bryant-angle singularity, a leg of zero length).
        """
        p, batched = _batch(pose, 6, "pose")
        raw = self._inner.check_pose(p)
        report = {
            "z": raw["z"],
            "stroke_margin": raw["stroke_margin"],
            "min_margin": np.asarray(raw["min_margin"]),
            "condition": np.asarray(raw["condition"]),
            "singularity_margin": np.asarray(raw["singularity_margin"]),
            "violations": [
                [{"leg": leg, "z": z, "amount": amount, "limit": limit} for leg, z, amount, limit in row]
                for row in raw["violations"]
            ],
        }
        if batched:
            return report
        out = {key: value[0] for key, value in report.items()}
        for key in ("min_margin", "condition", "singularity_margin"):
            out[key] = float(out[key])
        return out

    def check_trajectory(self, t: ArrayLike, poses: ArrayLike) -> None:
        """Checks the stroke limits along a sampled trajectory.

        Args:
            t: sample times (s), shape (T,).
            poses: p0 at those times, shape (T, 6).

        Raises:
            PoseError: at the first violation, naming the time, the leg and the amount.
        """
        times = _vector(t, None, "t")
        p, _ = _batch(poses, 6, "poses")
        self._inner.check_trajectory(times, p)

    def leg_frames(self, pose: ArrayLike) -> dict[str, Array]:
        """Orientations of each leg's housing and piston (Hahn 3c).

        Args:
            pose: p0, shape (6,) or (B, 6).

        Returns:
            ``{"housing": A, "piston": A}``, each shape (n, 3, 3) or (B, n, 3, 3): the
            rotation from the body frame to R, columns (e_x, e_y, e_z) with e_z along the leg
            (base to table) and e_x along the universal joint's second axis. For UPS legs the
            piston turns with the housing.

        Raises:
            PoseError: a universal joint in gimbal lock.
        """
        p, batched = _batch(pose, 6, "pose")
        housing, piston = self._inner.leg_frames(p)
        return {"housing": _unbatch(housing, batched), "piston": _unbatch(piston, batched)}

    def __repr__(self) -> str:
        return f"<Platform {self._config.name!r}: {self.n_legs} {self._config.leg_type} legs, stroke {self.stroke:g} m>"


def _as_float_array(x: ArrayLike, what: str) -> Array:
    try:
        return np.ascontiguousarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise _core.ArgumentError(f"argument: {what} is not an array of numbers ({exc})") from None


def _batch(x: ArrayLike, width: int, what: str) -> tuple[Array, bool]:
    a = _as_float_array(x, what)
    if a.ndim not in (1, 2) or a.shape[-1] != width:
        raise _core.ArgumentError(f"argument: {what} has shape {a.shape}, expected ({width},) or (B, {width})")
    return (a, True) if a.ndim == 2 else (a.reshape(1, width), False)


def _vector(x: ArrayLike, width: int | None, what: str) -> Array:
    a = _as_float_array(x, what)
    if a.ndim != 1 or (width is not None and a.shape[0] != width):
        expected = f"({width},)" if width is not None else "(T,)"
        raise _core.ArgumentError(f"argument: {what} has shape {a.shape}, expected {expected}")
    return a


def _unbatch(a: Array, batched: bool) -> Array:
    return a if batched else a[0]
