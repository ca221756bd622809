/**/runner:
  ros__parameters:
    name: method2
    description: "Yao et al. 2019, method 2: classic ILOS (Caharija 2016) + PID, REMUS-100, current [0.2, 0.2, 0] m/s, +/-20 % model uncertainty"
/**/guidance:
  ros__parameters:
    law: classic_ilos
/**/autopilot:
  ros__parameters:
    law: pid
