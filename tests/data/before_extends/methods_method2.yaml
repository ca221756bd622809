/**/guidance:
  ros__parameters:
    law: classic_ilos
/**/autopilot:
  ros__parameters:
    law: pid
