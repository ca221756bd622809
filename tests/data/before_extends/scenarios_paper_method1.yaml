/**/runner:
  ros__parameters:
    name: method1
