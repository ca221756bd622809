"""Improved ILOS guidance with adaptive attack and sideslip estimates, and the classic
ILOS baseline."""
