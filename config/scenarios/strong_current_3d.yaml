# The paper's path in a stronger 3-D current (beyond the paper): 0.42 m/s horizontal
# (north-east) with 0.05 m/s downwards, against the paper's 0.28 m/s level current. The
# classic ILOS's condition sigma < U_rd - 2 V_max (Caharija 2016) no longer holds for
# sigma = 0.25 m/s.
extends: paper_method1.yaml
/**/runner:
  ros__parameters:
    name: strong_current_3d
    description: "The paper's path, current [0.3, 0.3, 0.05] m/s, +-20 % model uncertainty"
/**/plant:
  ros__parameters:
    current:
      velocity: [0.3, 0.3, 0.05]
