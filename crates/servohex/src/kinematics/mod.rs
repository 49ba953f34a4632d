//! Kinematics of the platform: inverse and forward kinematics, Jacobians, leg motion, workspace checks.
