# Defaults of the path node.
path:
  ros__parameters: {}
