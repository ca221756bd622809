# Defaults of the autopilot node.
autopilot:
  ros__parameters: {}
