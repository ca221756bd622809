"""Starts the REMUS-100 path-following graph: the launch description and its reader, the
runner and launcher, the scenario loader, the paper run, the graph benchmark, the ENU view."""
