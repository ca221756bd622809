# The paper's scenario with harsher model error (beyond the paper): the plant's
# hydrodynamic coefficients are x1.5 of the nominal ones the autopilot uses for 0-120 s,
# nominal for 120-240 s and x0.6 from 240 s (the paper: x1.2, x1.0, x0.8).
extends: paper_method1.yaml
/**/runner:
  ros__parameters:
    name: harsh_model_error
    description: "The paper's path and current, hydrodynamic coefficients x1.5 / x1.0 / x0.6"
/**/plant:
  ros__parameters:
    uncertainty:
      times: [0.0, 120.0, 240.0]
      multipliers: [1.5, 1.0, 0.6]
