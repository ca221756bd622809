/**/runner:
  ros__parameters:
    name: method1_exact_gains
/**/autopilot:
  ros__parameters:
    basmc:
      k13: 1.0
