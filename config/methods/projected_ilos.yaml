# The projected ILOS (beyond the paper; docs/guidance.md) with the paper's BASMC autopilot:
# the LOS angles of (8) with adaptation on everywhere (smooth schedule, no boundary-layer
# switch) and the estimates bounded by smooth projection, so the improved ILOS's false
# equilibrium beside the path is gone. Its gains are config/guidance.yaml projected.*.
# A method file to put after a scenario file of conditions:
#   python -m auv_batch.batch config/scenarios/lawnmower.yaml config/methods/projected_ilos.yaml
/**/guidance:
  ros__parameters:
    law: projected_ilos
/**/autopilot:
  ros__parameters:
    law: basmc
