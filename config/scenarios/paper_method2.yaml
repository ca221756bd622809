# The paper's scenario, method 2: the classic ILOS of Caharija et al. 2016 with PID
# autopilots, on the same vehicle, current, uncertainty and path as method 1: method 1's
# scenario with the method file of method 2 (config/methods/method2.yaml) and its name.
extends: [paper_method1.yaml, ../methods/method2.yaml]
/**/runner:
  ros__parameters:
    name: method2
    description: "Yao et al. 2019, method 2: classic ILOS (Caharija 2016) + PID, REMUS-100, current [0.2, 0.2, 0] m/s, +/-20 % model uncertainty"
