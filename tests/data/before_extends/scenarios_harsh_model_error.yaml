/**/runner:
  ros__parameters:
    name: harsh_model_error
    description: "The paper's path and current, hydrodynamic coefficients x1.5 / x1.0 / x0.6"
/**/plant:
  ros__parameters:
    uncertainty:
      times: [0.0, 120.0, 240.0]
      multipliers: [1.5, 1.0, 0.6]
