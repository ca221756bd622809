"""Desired 3-D path (lines, arcs, helices) and the adaptive virtual target of the
Serret-Frenet error model."""
