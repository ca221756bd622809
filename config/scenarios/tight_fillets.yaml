# The paper's path and conditions with 3 m fillets (beyond the paper): every
# corner and the junction at waypoint 2 ask for a radius of 3 m, half the 6.04 m turn
# radius (6.59 m in the vertical plane) that the REMUS-100 holds at u_rd = 1 m/s with a
# fin at its limit (auv_path.feasibility). The path node warns at start
# (path.feasibility: warn; refuse stops it):
#   python -m auv_batch.batch --fast config/scenarios/tight_fillets.yaml
extends: paper_method1.yaml
/**/runner:
  ros__parameters:
    name: tight_fillets
    description: "The paper's path with 3 m fillets: tighter than the vehicle can turn"
/**/path:
  ros__parameters:
    path:
      fillet_radius: 3.0
