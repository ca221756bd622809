# Method 2 of the paper (classic ILOS of Caharija et al. 2016 + PID autopilots), as a
# method file to put after a scenario file of other conditions:
#   python -m auv_bringup.run config/scenarios/lawnmower.yaml config/methods/method2.yaml --name lawnmower-method2
/**/guidance:
  ros__parameters:
    law: classic_ilos
/**/autopilot:
  ros__parameters:
    law: pid
