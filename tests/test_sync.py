"""Input matching by stamp (auv_common.sync.StampSync)."""

from auv_common.sync import StampSync


def test_exact_mode_matches_same_stamps_once():
    sync = StampSync(('target', 'odometry'), 'target')
    assert sync.put('odometry', 0, 'o0') is None
    assert sync.put('target', 0, 't0') == (0, {'target': 't0', 'odometry': 'o0'})
    assert sync.put('target', 0, 't0') is None          # not computed twice
    assert sync.put('odometry', 100, 'o1') is None


def test_exact_mode_survives_interleaved_instants():
    """Odometry of t_1 and t_2 before the target of t_1 (a fast replay)."""
    sync = StampSync(('target', 'odometry'), 'target')
    assert sync.put('odometry', 100, 'o1') is None
    assert sync.put('odometry', 200, 'o2') is None
    assert sync.put('target', 100, 't1') == (100, {'target': 't1', 'odometry': 'o1'})
    assert sync.put('target', 200, 't2') == (200, {'target': 't2', 'odometry': 'o2'})


def test_exact_mode_drops_an_instant_older_than_the_last_computed():
    sync = StampSync(('target', 'odometry'), 'target')
    sync.put('odometry', 200, 'o2')
    assert sync.put('target', 200, 't2') is not None
    sync.put('odometry', 100, 'o1')
    assert sync.put('target', 100, 't1') is None


def test_latest_mode_computes_on_the_trigger_with_the_newest_others():
    sync = StampSync(('target', 'odometry'), 'target', mode='latest')
    sync.put('odometry', 90, 'o')
    assert sync.put('target', 100, 't') == (100, {'target': 't', 'odometry': 'o'})
