"""Shared conventions of the REMUS-100 path-following stack: topic names, frames, parameter files, vehicle parameters, message conversions."""
