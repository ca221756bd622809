# Method 1 with every BASMC gain exactly as the paper prints it (k13 = 1). On Prestero's
# coupled REMUS-100 model this pitch loop limit-cycles (see config/autopilot.yaml); the
# project's default k13 = 2 does not.
extends: paper_method1.yaml
/**/runner:
  ros__parameters:
    name: method1_exact_gains
/**/autopilot:
  ros__parameters:
    basmc:
      k13: 1.0
