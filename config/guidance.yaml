# Defaults of the guidance node.
guidance:
  ros__parameters: {}
