/**/path:
  ros__parameters:
    path:
      transition: clothoid
