//! Servopneumatic and servohydraulic actuators: valves, chambers, friction, end stops.
