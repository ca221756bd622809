"""Batch work without ROS: the batch runner on the same cores, the numba plant, Monte Carlo
sweeps, the scenario matrix, the batch benchmark. See docs/batch.md."""
