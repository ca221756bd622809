# Defaults of the recorder (auv_bag recorder, like `ros2 bag record`) and of the
# replay (auv_bag replay / python -m auv_bag.replay, like `ros2 bag play`).
# See docs/recording.md.
/**/recorder:
  ros__parameters:
    # Bag folder to create (must not exist yet); empty: rosbag2_YYYY_MM_DD-HH_MM_SS in
    # the current directory.
    output: ''
    # Full topic names to record; empty: every topic of auv_common.interfaces (under
    # the namespace /auv, with /clock and /diagnostics).
    topics: []
    # Also record every other topic that appears on the graph (polled every
    # discovery_period).
    all: false
    # Full topic names whose publishers the recorder must have matched before it
    # subscribes to the plant's odometry. A lockstep plant starts once its graph's nodes,
    # the recorder among them, listen to odometry (plant start_subscribers), so the run
    # then starts only when the recorder hears the nodes' answers too: one that
    # discovered a node late (seen under load: over 2 s) missed that node's first
    # instants. Empty (and no graph_answers, below): subscribe at once.
    start_after: []
    # The answer topics of the graph the launch file starts (it sets them: path target
    # and errors, guidance reference, autopilot commands; relative names are under the
    # recorder's namespace; '' is none): the start gate waits for those of them that
    # are recorded, as for start_after. At a stop the recorder also goes on receiving
    # (at most 5 s) until their publishers have gone: the autopilot's last safe command
    # is in the bag although ros2 launch stops every node at once.
    graph_answers: []
    # Wall seconds between polls of the graph for publishers and new topics.
    discovery_period: 0.5
    # Uncompressed bytes per MCAP chunk before it is compressed and written.
    chunk_size: 1048576
    # Wall seconds after which a partly filled chunk is written anyway (what a killed
    # recorder loses at most).
    flush_period: 1.0
    # Chunk compression: zstd, lz4 or none.
    compression: zstd
    # With use_sim_time: wall seconds to wait for the first /clock before logging on
    # wall time instead.
    clock_wait: 10.0
    # Subscription reliability of volatile topics: reliable never loses a message while
    # the publisher still holds it (its history: 1000 messages); best_effort loads a
    # lockstep graph less but loses messages when the recorder falls behind (seen on a
    # loaded machine at x30: 278 of 2494 instants, and the run's verdict was degraded).
    # Latched topics and the graph's answers (auv_common.interfaces.ANSWERS: the
    # verdict counts every instant of them) are always subscribed reliable.
    reliability: reliable
    # A scenario file whose text is written into the bag as <namespace>/scenario
    # (std_msgs/String), so that the bag describes its run; empty: none. The launch
    # file gives it its `scenario` argument (the runner: the resolved scenario).
    scenario_file: ''

/**/replay:
  ros__parameters:
    # The replay paces itself on the wall clock (and publishes /clock with `clock`).
    use_sim_time: false
    # The bag folder (or its .mcap file) to play.
    bag: ''
    # Speed factor over the recorded timing; 0: as fast as possible, order kept.
    rate: 1.0
    # Full topic names to play; empty: every topic of the bag.
    topics: []
    # Remappings "from:=to" of recorded topic names.
    remap: []
    # Publish /clock from the bag's log times (and drop the bag's own /clock).
    clock: false
    # Wall seconds to wait, at most, for subscribers to match before playing.
    start_delay: 2.0
    # Subscriber counts to wait for before playing, "topic:=N" (published names, after
    # remapping): play starts only when each listed topic has N matched subscribers, and
    # the replay fails, naming the topic, when they are not there within start_delay.
    # Empty: wait until every topic has one subscriber, or start_delay has passed.
    wait_for: []
    # Wall seconds to wait, at most, after the last message for the reliable
    # subscribers to acknowledge what was published (a warning names the topics that are
    # not acknowledged by then). Fast DDS asks for the last acknowledgements with its
    # periodic heartbeat (3 s by default): 2 s here was often too short (seen: 2.99 s).
    end_delay: 5.0
