# The paper's improved ILOS (8) with the actuator-aware BASMC (docs/autopilot.md): method 1
# whose autopilot asks of the fins and the propeller only what they can deliver. A method
# file to put after a scenario file:
#   python -m auv_batch.batch --fast config/scenarios/turn120_climb.yaml config/methods/method1_aware.yaml
/**/guidance:
  ros__parameters:
    law: improved_ilos
/**/autopilot:
  ros__parameters:
    law: basmc_aware
