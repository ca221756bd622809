# Beyond the paper, the whole design against the issues of the paper's method 1 on
# scenarios it never tried: curvature-continuous transitions between the path's segments
# (path.transition: clothoid, docs/path.md: r_F and q_F no longer step) and the ILOS
# without the false equilibrium (guidance law projected_ilos, docs/guidance.md), with
# the paper's BASMC. To layer after a scenario file:
#   python -m auv_batch.batch --fast config/scenarios/turn120_climb.yaml config/methods/projected_clothoid.yaml
extends: ../scenarios/clothoid.yaml
/**/guidance:
  ros__parameters:
    law: projected_ilos
