# The path option of curvature-continuous transitions (docs/path.md): corners
# and helix-line junctions rounded by Euler spirals instead of circular arcs, so that the
# frame rates q_F and r_F that the autopilots feed forward no longer step at the ends of
# every fillet. A layer to put after any scenario (and a method file):
#   python -m auv_batch.batch --fast config/scenarios/turn120_climb.yaml config/scenarios/clothoid.yaml
#   python -m auv_bringup.run config/scenarios/paper_method2.yaml config/scenarios/clothoid.yaml --name method2-clothoid
/**/path:
  ros__parameters:
    path:
      transition: clothoid
