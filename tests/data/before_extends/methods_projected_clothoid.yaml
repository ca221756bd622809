/**/path:
  ros__parameters:
    path:
      transition: clothoid
/**/guidance:
  ros__parameters:
    law: projected_ilos
