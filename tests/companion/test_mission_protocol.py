"""The mission download as a pure state machine: messages and time in, requests out."""
from companion import mission_protocol as mp


def _item(seq):
    return mp.Item(seq, 6, 16, 0, 1, 0, 0, 0, 0, 350000000 + seq, 1398000000, 0)


def test_a_download_asks_for_each_item_in_turn_and_acks_at_the_end():
    d, out = mp.start(mp.Download(), 0.0)
    assert out == [mp.RequestList()] and d.phase == mp.Phase.WAIT_COUNT
    d, out = mp.on_count(d, 3, 0, 0.1)
    assert out == [mp.RequestItem(0)]
    d, out = mp.on_item(d, _item(0), 0, 0.2)
    assert out == [mp.RequestItem(1)]
    d, out = mp.on_item(d, _item(0), 0, 0.25)      # a repeat (our retry crossed it): ignored
    assert out == [] and d.next_seq == 1
    d, out = mp.on_item(d, _item(1), 0, 0.3)
    d, out = mp.on_item(d, _item(2), 0, 0.4)
    assert out == [mp.Ack(mp.MAV_MISSION_ACCEPTED)] and d.phase == mp.Phase.DONE
    assert [i.seq for i in d.items] == [0, 1, 2]


def test_a_lost_request_is_sent_again_after_the_timeout_then_the_download_fails():
    d, _ = mp.start(mp.Download(timeout_s=1.5, retries=2), 0.0)
    d, out = mp.on_count(d, 2, 0, 0.1)
    assert mp.on_time(d, 1.5)[1] == []                       # not yet: 1.6 s is the deadline
    d, out = mp.on_time(d, 1.6)
    assert out == [mp.RequestItem(0)] and d.tries == 1
    d, out = mp.on_time(d, 3.1)
    assert out == [mp.RequestItem(0)] and d.tries == 2
    d, out = mp.on_time(d, 4.6)
    assert out == [] and d.phase == mp.Phase.FAILED
    assert d.error == "no mission item 0 of 2 after 3 requests 1.5 s apart"


def test_an_answer_resets_the_retries_and_other_mission_types_are_ignored():
    d, _ = mp.start(mp.Download(), 0.0)
    d, out = mp.on_time(d, 1.5)
    assert out == [mp.RequestList()] and d.tries == 1
    assert mp.on_count(d, 5, 1, 1.6) == (d, [])              # a fence count is not ours
    d, out = mp.on_count(d, 1, 0, 1.7)
    assert d.tries == 0 and out == [mp.RequestItem(0)]
    d, out = mp.on_ack(d, 4, 0)                              # the autopilot gave up (MAV_MISSION_INVALID_SEQUENCE...)
    assert d.phase == mp.Phase.FAILED and "MISSION_ACK 4" in d.error
