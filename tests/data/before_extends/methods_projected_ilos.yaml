/**/guidance:
  ros__parameters:
    law: projected_ilos
/**/autopilot:
  ros__parameters:
    law: basmc
