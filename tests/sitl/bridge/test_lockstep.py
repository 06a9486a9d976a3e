from sitl.bridge.lockstep import FrameAction, Lockstep

A, B = ("127.0.0.1", 40000), ("127.0.0.1", 40001)


def test_in_order_frames_step_and_repeats_do_not():
    ls = Lockstep()
    first = ls.classify(0, A)
    assert first.action is FrameAction.STEP and first.first
    assert ls.classify(1, A).action is FrameAction.STEP and not ls.classify(2, A).first
    v = ls.classify(2, A)
    assert v.action is FrameAction.REPEAT and v.reason == "frame 2 again"
    assert ls.classify(3, A).action is FrameAction.STEP
    assert (ls.frames, ls.repeats, ls.lost, ls.resets) == (4, 1, 0, 0)


def test_a_gap_steps_once_and_counts_the_lost_frames():
    ls = Lockstep()
    ls.classify(10, A)
    v = ls.classify(14, A)
    assert (v.action, v.lost_frames, v.reason) == (FrameAction.STEP, 3, "3 frames lost before 14")
    assert ls.lost == 3


def test_count_going_back_or_a_new_peer_at_zero_is_a_restart():
    ls = Lockstep()
    for n in range(5):
        ls.classify(n, A)
    v = ls.classify(0, B)
    assert v.action is FrameAction.RESET and "went back from 4 to 0" in v.reason
    ls2 = Lockstep()
    ls2.classify(0, A)
    v = ls2.classify(0, B)   # restarted before its first frame was answered: same count, new peer
    assert v.action is FrameAction.RESET and "new firmware" in v.reason
    assert ls2.classify(1, B).action is FrameAction.STEP
