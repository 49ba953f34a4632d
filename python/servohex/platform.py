"""The kinematics and mechanics of a platform: inverse and forward kinematics, Jacobians,
workspace checks; mass matrix, forward dynamics (NM, RM and the full-coordinate reference
NM-DAE), joint loads, static leg forces, the linear model LM and the bodies' mass properties.

Conventions (as everywhere in servohex): SI units; inertial frame R at the base centre, z up;
table frame L0 at the reference point P0. A pose is p0 = (x, y, z, phi, theta, psi) with
Bryant angles, A_RL0 = Rx(phi) Ry(theta) Rz(psi); a velocity is v0 = (r_dot in R, omega in
L0), as in Hahn eq. 2b. Leg i's actuator displacement z_i is measured from its chamber-I end
stop, 0 <= z_i <= stroke.

Leg forces F_i (N) are positive when the actuator pushes the table away from the base. The
mechanics models share one form, M(p0) v0_dot = -q_G(p0, v0) - q_W(p0) + J_t6(p0)^T F
(Hahn eq. 1b).

Every method except :meth:`Platform.linearize` and :meth:`Platform.geometry` takes one pose,
shape (6,), or a batch, shape (B, 6), and returns results with the same leading axis; a
batch has at most ``servohex._core.MAX_BATCH`` (2^20) rows.

Inputs are checked where they enter, before anything is computed from them: a pose must be
finite with |x|, |y|, |z| <= 1000 m and |phi|, |theta|, |psi| <= 2 pi (else
:class:`servohex.PoseError` naming the coordinate), a velocity finite with components up to
1000 m/s and 1000 rad/s, leg forces finite with |F_i| <= 1e8 N (else
:class:`servohex.ArgumentError` naming the argument, the value and the range).

>>> import servohex as sx
>>> platform = sx.Platform(sx.load("hahn-map"))
>>> pose = platform.home_pose
>>> forces = platform.static_leg_forces(pose)
>>> rest = platform.forward_dynamics(pose, [0.0] * 6, forces)  # ~0: the forces hold the pose
"""

from __future__ import annotations

import dataclasses
import numbers
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from .config import Config

__all__ = ["Linearization", "Platform"]

Array = NDArray[np.float64]


@dataclasses.dataclass(frozen=True, eq=False)
class Linearization:
    """A linear model of the mechanics about an operating point (Hahn eq. 9):
    d/dt (x - x_c) = A (x - x_c) + B (u - u_c) + f_c, with x = (p0, v0) and one input per
    leg (``input_unit``: ``"N"`` for leg forces, ``"Pa"`` for pressure differences)."""

    model: str
    """``"NM"`` or ``"RM"``."""
    input_unit: str
    A: Array
    """State matrix, shape (12, 12)."""
    B: Array
    """Input matrix, shape (12, n)."""
    x_c: Array
    """Operating state (p0, v0), shape (12,)."""
    u_c: Array
    """Operating input, shape (n,): at rest, the input that holds the pose."""
    f_c: Array
    """f(x_c, u_c), shape (12,): zero at an equilibrium."""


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
        """Actuator displacements z = t_t(p0) (Hahn eq. 3a).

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
        """The Jacobian J_t6 with z_dot = J_t6 v0 (Hahn eq. 3a).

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
        """The pose p0 with t_t(p0) = z, by damped Newton (Hahn eq. 3b).

        Args:
            z: actuator displacements (m), shape (n,) or (B, n). A batch is solved row by
                row, each row starting from the previous row's solution (a trajectory).
            guess: starting pose, shape (6,). Default: this platform's last solution, else
                the home pose.
            tolerance: converged when max_i |t_t,i(p0) - z_i| < tolerance (m);
                0 < tolerance <= 1e-3 m.
            max_iterations: iteration cap per solve, an integer 1 to 1000.
            stroke_tolerance: z may lie this far outside [0, stroke] (m); 0 to stroke.

        Returns:
            p0, shape (6,) or (B, 6).

        Raises:
            ForwardKinematicsError: z outside the stroke, no convergence (the message names
                the residual), or convergence to another assembly mode.
            ArgumentError: an option outside its range (the message names it).
        """
        zz, batched = _batch(z, self.n_legs, "z")
        if guess is not None:
            start = _vector(guess, 6, "guess")
        elif self._last_pose is not None:
            start = self._last_pose
        else:
            start = self.home_pose
        poses, _, _ = self._inner.forward_kinematics(
            zz,
            start,
            tolerance=_real(tolerance, "tolerance"),
            max_iterations=max_iterations,
            stroke_tolerance=_real(stroke_tolerance, "stroke_tolerance"),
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
        report: dict[str, Any] = {
            "z": raw["z"],
            "stroke_margin": raw["stroke_margin"],
            "min_margin": np.asarray(raw["min_margin"]),
            "condition": np.asarray(raw["condition"]),
            "singularity_margin": np.asarray(raw["singularity_margin"]),
            "violations": [[{"leg": leg, "z": z, "amount": amount, "limit": limit} for leg, z, amount, limit in row] for row in raw["violations"]],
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
        """Orientations of each leg's housing and piston (Hahn eq. 3c).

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

    # --- mechanics (Hahn sec. 2.1) ------------------------------------------------------

    def mass_matrix(self, pose: ArrayLike, model: str = "NM") -> Array:
        """The generalised mass matrix M(p0) of M v0_dot = -q_G - q_W + J_t6^T F (Hahn eq. 1b).

        Args:
            pose: p0, shape (6,) or (B, 6).
            model: ``"NM"`` (table, housings and pistons; Hahn eq. 2c, Hahn eq. 2d,
                Hahn eq. 2e) or ``"RM"`` (the table alone, massless legs; Hahn eq. 7).

        Returns:
            M, shape (6, 6) or (B, 6, 6), symmetric positive definite; rows and columns
            ordered as v0 = (r_dot in R, omega in L0), so the blocks are kg, kg m and kg m².

        Raises:
            PoseError: a leg of zero length or a universal joint in gimbal lock (NM).
        """
        p, batched = _batch(pose, 6, "pose")
        return _unbatch(_core.mass_matrix(self._inner, p, str(model)), batched)

    def forward_dynamics(self, pose: ArrayLike, vel: ArrayLike, leg_forces: ArrayLike, model: str = "NM") -> Array:
        """The table acceleration v0_dot for given leg forces (Hahn eq. 1b).

        Args:
            pose: p0, shape (6,) or (B, 6).
            vel: v0 = (r_dot in R, omega in L0), same shape as ``pose``.
            leg_forces: F (N), one per leg, shape (n,) or (B, n); positive when the actuator
                pushes the table away from the base (along the leg on the piston, against it
                on the housing).
            model: ``"NM"`` (projected 13-body model), ``"RM"`` (table alone) or ``"NM-DAE"``
                (the same bodies in full coordinates with joint constraints and Lagrange
                multipliers; an independent reference, much slower).

        Returns:
            v0_dot = (r_ddot of P0 in R, omega_dot in L0), shape (6,) or (B, 6).

        Raises:
            PoseError: a degenerate leg. MechanicsError: a singular mass or constraint matrix.
        """
        p, batched = _batch(pose, 6, "pose")
        v, _ = _batch(vel, 6, "vel")
        f, _ = _batch(leg_forces, self.n_legs, "leg_forces")
        return _unbatch(_core.forward_dynamics(self._inner, p, v, f, str(model)), batched)

    def joint_forces(self, pose: ArrayLike, vel: ArrayLike, leg_forces: ArrayLike) -> dict[str, Any]:
        """The joint reaction loads of every leg from the full-coordinate model NM-DAE.

        Each joint's load is the force and moment the joint exerts on its distal body (the
        body farther from the base along the leg); the proximal body feels the opposite.
        All vectors are in R (inertial frame).

        - ``"base"``: the universal joint at B_i, on the housing; moment about B_i.
        - ``"middle"``: the prismatic (UPS) or cylindrical (UPU) joint, on the piston from
          the housing; moment about the table joint centre S_i. The actuator force F_i along
          the leg is not part of it.
        - ``"top"``: the spherical (UPS) or universal (UPU) joint at S_i, on the table;
          moment about S_i (zero up to round-off for a spherical joint).

        Args:
            pose, vel, leg_forces: as for :meth:`forward_dynamics`.

        Returns:
            ``{"base": {"force": ..., "moment": ...}, "middle": {...}, "top": {...},
            "v0_dot": ..., "acceleration_residual": ...}``: forces (N) and moments (N m) of
            shape (n, 3) (row i is leg i) or (B, n, 3); ``v0_dot`` the table acceleration as
            from :meth:`forward_dynamics` with ``model="NM-DAE"``, shape (6,) or (B, 6);
            ``acceleration_residual`` the largest violation of the acceleration-level
            constraints by the solution, a float or shape (B,).
        """
        p, batched = _batch(pose, 6, "pose")
        v, _ = _batch(vel, 6, "vel")
        f, _ = _batch(leg_forces, self.n_legs, "leg_forces")
        raw = _core.joint_forces(self._inner, p, v, f)

        def load(force: Array, moment: Array) -> dict[str, Array]:
            return {"force": _unbatch(force, batched), "moment": _unbatch(moment, batched)}

        residual = np.asarray(raw["acceleration_residual"])
        return {
            "base": load(raw["base_force"], raw["base_moment"]),
            "middle": load(raw["middle_force"], raw["middle_moment"]),
            "top": load(raw["top_force"], raw["top_moment"]),
            "v0_dot": _unbatch(raw["v0_dot"], batched),
            "acceleration_residual": residual if batched else float(residual[0]),
        }

    def static_leg_forces(self, pose: ArrayLike, model: str = "NM") -> Array:
        """The leg forces that hold a pose at rest against gravity: J_t6^T F = q_W(p0).

        Args:
            pose: p0, shape (6,) or (B, 6).
            model: ``"NM"`` (legs with mass), ``"RM"`` (massless legs) or ``"NM-DAE"`` (the
                same as NM, from the full-coordinate equations without J_t6).

        Returns:
            F (N, positive extending), shape (n,) or (B, n); for n > 6 legs the least-norm
            forces (an internal preload that does not move the table may be added).

        Raises:
            MechanicsError: a singular pose (the legs cannot hold it).
        """
        p, batched = _batch(pose, 6, "pose")
        return _unbatch(_core.static_leg_forces(self._inner, p, str(model)), batched)

    def linearize(
        self,
        pose: ArrayLike,
        model: str = "NM",
        *,
        vel: ArrayLike | None = None,
        input: ArrayLike | None = None,
        area: float | ArrayLike | None = None,
        damping: float | ArrayLike = 0.0,
    ) -> Linearization:
        """LM: the mechanics linearised by exact (automatic) differentiation (Hahn eq. 9).

        With state x = (p0, v0) (12,) and one input u_i per leg, x_dot = f(x, u) with
        p0_dot = T0(p0) v0 and v0_dot from Hahn eq. 1b with the leg forces
        F_i = A_i u_i - D_i z_dot_i (Hahn eq. 2f). The linear model about (x_c, u_c) is
        d/dt (x - x_c) = A (x - x_c) + B (u - u_c) + f_c.

        Args:
            pose: p0c, shape (6,).
            model: ``"NM"`` or ``"RM"``.
            vel: v0 at the operating point, shape (6,); default 0 (at rest).
            input: u_c, shape (n,); default: the input that holds ``pose`` at rest (then,
                with ``vel`` = 0, the operating point is an equilibrium and f_c = 0).
            area: A_i: None (default) makes the input the leg force itself (N); a number or
                one value per leg (m²) makes it the pressure difference p_L (Pa), as in Hahn.
            damping: D_i, viscous actuator damping (N s/m), one number or one per leg.

        Returns:
            A :class:`Linearization` with ``A`` (12, 12), ``B`` (12, n), ``x_c``, ``u_c``,
            ``f_c``.
        """
        n = self.n_legs
        gain = [1.0] * n if area is None else _per_leg(area, n, "area")
        damp = _per_leg(damping, n, "damping")
        p = _vector(pose, 6, "pose")
        name = str(model)
        if vel is None and input is None:
            raw = _core.linearize_at_rest(self._inner, p, model=name, gain=gain, damping=damp)
        else:
            v = np.zeros(6) if vel is None else _vector(vel, 6, "vel")
            u = _core.equilibrium_input(self._inner, p, model=name, gain=gain, damping=damp) if input is None else _vector(input, n, "input")
            raw = _core.linearize(self._inner, p, v, u, model=name, gain=gain, damping=damp)
        return Linearization(
            model=raw["model"],
            input_unit="N" if area is None else "Pa",
            A=raw["a"],
            B=raw["b"],
            x_c=raw["x_c"],
            u_c=raw["u_c"],
            f_c=raw["f_c"],
        )

    def geometry(self, pose: ArrayLike | None = None) -> dict[str, Any]:
        """Joint layout and mass properties of every body, for export to other engines.

        Frames (all right-handed, SI units):

        - R: inertial, origin at the base centre, z up; gravity (0, 0, -``gravity``).
        - L0 (table): origin at the reference point P0, moving with the table; at the pose
          p0 it is placed at r = p0[:3] with rotation A_RL0 = Rx(phi) Ry(theta) Rz(psi).
        - housing i: origin at the base joint B_i, z along the leg (base to table), x along
          the universal joint's second axis a1 x z / |a1 x z| (a1 = ``base_joint_axes[i]``),
          y = z x x.
        - piston i: origin at the table joint S_i; axes as the housing's (UPS) or, for UPU
          legs, z along the leg and x = c1 x z / |c1 x z| with c1 the table joint's fixed
          axis in R.

        Args:
            pose: the pose at which ``origin`` and ``rotation`` of each body are given,
                shape (6,); default the home pose.

        Returns:
            A dict:

            - ``n_legs``, ``leg_type`` (``"UPS"`` or ``"UPU"``), ``length_at_zero`` (m),
              ``stroke`` (m), ``gravity`` (m/s², magnitude), ``pose`` (6,);
            - ``base_joints`` (n, 3): B_i in R; ``table_joints`` (n, 3): the table joint
              centres in L0, relative to P0;
            - ``base_joint_axes`` (n, 3): unit fixed axes of the base universal joints, in R;
              ``table_joint_axes`` (n, 3): unit fixed axes of the table universal joints, in
              L0 (zero rows for UPS legs, which have spherical joints there);
            - ``table`` (the table with its payload), ``housings`` and ``pistons`` (lists of
              n): each a dict with ``mass`` (kg), ``com`` (3,) the centre of mass in the
              body's own frame (m), ``inertia`` (3, 3) about the centre of mass in the body's
              axes (kg m²), ``frame`` (the frame's name), and at ``pose`` its ``origin`` (3,)
              in R and ``rotation`` (3, 3), A_R,body (columns: the body axes in R).
        """
        p = self.home_pose if pose is None else _vector(pose, 6, "pose")
        raw = _core.geometry(self._inner, p)
        second = "the housing's axes" if raw["leg_type"] == "UPS" else "x along the table joint's second axis"
        return {
            **raw,
            "table": {**raw["table"], "frame": "L0 (table with payload): origin P0"},
            "housings": [
                {**body, "frame": f"housing {i}: origin B_{i}, z along the leg, x along the base joint's second axis"} for i, body in enumerate(raw["housings"])
            ],
            "pistons": [{**body, "frame": f"piston {i}: origin at table joint S_{i}, {second}"} for i, body in enumerate(raw["pistons"])],
        }

    def __repr__(self) -> str:
        return f"<Platform {self._config.name!r}: {self.n_legs} {self._config.leg_type} legs, stroke {self.stroke:g} m>"


def _as_float_array(x: ArrayLike, what: str) -> Array:
    """``x`` as a C-contiguous float64 array; a batch (first axis) longer than the core's
    cap is refused before it is copied."""
    try:
        a = np.asarray(x)
        if np.iscomplexobj(a):
            raise TypeError("complex values")
        if a.ndim >= 1 and a.shape[0] > _core.MAX_BATCH:
            raise _core.ArgumentError(f"argument: {what} has {a.shape[0]} rows: expected at most {_core.MAX_BATCH} per call (split the batch)")
        return np.ascontiguousarray(a, dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as exc:
        raise _core.ArgumentError(f"argument: {what} is not an array of numbers ({exc})") from None


def _real(x: Any, what: str) -> float:
    """A real number argument as a float; its range is checked by the core."""
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, (numbers.Real, np.floating, np.integer)):
        raise _core.ArgumentError(f"argument: {what} = {x!r}: expected a real number")
    try:
        return float(x)
    except OverflowError:
        raise _core.ArgumentError(f"argument: {what}: a number beyond the range of a 64-bit float") from None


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


def _per_leg(x: float | ArrayLike, n: int, what: str) -> list[float]:
    a = _as_float_array(x, what).reshape(-1)
    if a.size == 1:
        a = np.repeat(a, n)
    if a.size != n:
        raise _core.ArgumentError(f"argument: {what} has {a.size} entries, expected 1 or {n} (one per leg)")
    return [float(v) for v in a]
