/**/guidance:
  ros__parameters:
    law: improved_ilos
/**/autopilot:
  ros__parameters:
    law: basmc_aware
