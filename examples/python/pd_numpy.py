"""PD on the actuator displacements behind the kinematic prefilter (Hahn sec. 3, Hahn eq. 3a),
written in numpy: the built-in controller "PD" as a controller of your own.

    python examples/python/pd_numpy.py    # runs it beside the built-in PD and prints the gap
"""

import numpy as np

import servohex as sx


class NumpyPD:
    """u_i = k_p (z_d,i - z_i) + k_d (z_dot_d,i - z_dot_i), with z_d = t_t(p0_d) and
    z_dot_d = J_t6(p0_d) v0_d from the reference pose and its rate."""

    name = "PD-NUMPY"
    sensors = ("z", "z_dot")  # actuator displacements and velocities
    command = "voltage"  # the valve voltage of a pneumatic plant (V)

    def __init__(self, config: sx.Config) -> None:
        self.platform = sx.Platform(config)
        gains = config.to_dict()["control"]["pd"]
        self.kp, self.kd = gains["kp"], gains["kd"]  # V/m, V s/m

    def step(self, t: float, y: sx.user_controller.Measurements, r: sx.user_controller.Reference) -> np.ndarray:
        z_d = self.platform.inverse_kinematics(r.pose)
        theta, psi = r.pose[4], r.pose[5]
        # Bryant-angle rates -> angular velocity in L0 (Hahn eq. 2b: p0_dot = T0 v0)
        body = np.array(
            [
                [np.cos(theta) * np.cos(psi), np.sin(psi), 0.0],
                [-np.cos(theta) * np.sin(psi), np.cos(psi), 0.0],
                [np.sin(theta), 0.0, 1.0],
            ]
        )
        v0 = np.concatenate([r.velocity[:3], body @ r.velocity[3:]])
        z_dot_d = self.platform.jacobian(r.pose) @ v0
        return self.kp * (z_d - y.z) + self.kd * (z_dot_d - y.z_dot)


if __name__ == "__main__":
    cfg = sx.load("hahn-map")
    mine = sx.simulate(cfg, signal=sx.signals.circle(), controller=NumpyPD(cfg), t_end=3.0)
    builtin = sx.simulate(cfg, signal=sx.signals.circle(), controller="PD", t_end=3.0)
    print(f"largest pose difference: {np.abs(mine.pose - builtin.pose).max():.2e} m or rad")
    print(f"controller CPU time per sample: {mine.controller_time_median * 1e6:.1f} us (PD in Rust: {builtin.controller_time_median * 1e6:.2f} us)")
