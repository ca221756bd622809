# Defaults of the plant node.
plant:
  ros__parameters: {}
