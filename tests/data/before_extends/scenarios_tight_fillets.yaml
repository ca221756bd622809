/**/runner:
  ros__parameters:
    name: tight_fillets
    description: "The paper's path with 3 m fillets: tighter than the vehicle can turn"
/**/path:
  ros__parameters:
    path:
      fillet_radius: 3.0
