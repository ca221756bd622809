"""REMUS-100 6-DOF vehicle plant (Prestero 2001) with ocean current, model uncertainty and
actuator limits."""
