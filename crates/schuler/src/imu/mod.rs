//! Inertial sensor error models and IMU simulation (to be written).
