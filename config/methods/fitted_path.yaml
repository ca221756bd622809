# The waypoint path fitted to the described vehicle (auv_path.fitting, docs/path.md): where
# the path asks for more than the vehicle.* description holds at u_rd with the margin
# path.fit_margin (radii x1.5, slopes /1.5 by default), the path node lays steep legs down,
# grows the helix and fillet radii, lengthens legs too short for the fillets, and logs each
# change. The fit is over ground in path.feasibility_current (the mission's current, default
# the paper's 0.283 m/s) + path.feasibility_current_margin: the loader refuses the layer on a
# scenario whose plant current is stronger (strong_current_3d.yaml: set
# path.feasibility_current to at least 0.427 after it). A layer to put after a scenario:
#   python -m auv_batch.batch --fast config/scenarios/tight_fillets.yaml config/methods/fitted_path.yaml
#   python -m auv_batch.batch --fast config/scenarios/dive80.yaml config/methods/fitted_path.yaml
/**/path:
  ros__parameters:
    path:
      fit_to_vehicle: true
