# Beyond the paper, both new laws: the ILOS without the false equilibrium
# (guidance law projected_ilos, docs/guidance.md) and the actuator-aware BASMC
# (autopilot law basmc_aware, docs/autopilot.md). To layer after a scenario file:
#   python -m auv_batch.batch config/scenarios/lawnmower.yaml config/methods/projected_aware.yaml
extends: projected_ilos.yaml
/**/autopilot:
  ros__parameters:
    law: basmc_aware
