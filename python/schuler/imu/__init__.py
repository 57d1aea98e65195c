"""Inertial sensor error models, presets and IMU simulation (to be written)."""
