"""Runs, records, replays and compares scenarios of the REMUS-100 path-following graph."""
