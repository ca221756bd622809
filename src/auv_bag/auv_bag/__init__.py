"""Recording and playing rosbag2 (MCAP) bags of the graph: the recorder node, its writer and
schema, the independent reader, replay, reindexing. See docs/recording.md."""
