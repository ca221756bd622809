"""Backstepping adaptive sliding-mode autopilot (BASMC), the PID baseline and the actuator
mapping."""
