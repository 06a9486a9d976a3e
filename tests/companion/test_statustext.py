"""MAVLink 2 STATUSTEXT chunks: the exact fields a ground station reassembles."""
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from companion.statustext import CHUNK_CHARS, Reassembly, chunks, next_id


def test_a_short_text_is_one_frame_with_id_zero():
    assert [(c.text, c.id, c.chunk_seq) for c in chunks("companion: commanding", 7)] == [(b"companion: commanding", 0, 0)]
    assert len(chunks("x" * 50, 7)) == 1


def test_a_long_text_is_split_into_50_char_chunks_with_one_id_and_the_last_nul_terminated():
    text = "companion: mission download failed: no mission item 3 of 7 after 6 requests 1.5 s apart"
    cs = chunks(text, 42)
    assert [c.chunk_seq for c in cs] == [0, 1] and {c.id for c in cs} == {42}
    assert cs[0].text == text.encode()[:50] and cs[1].text == text.encode()[50:]
    # encoded as MAVLink sends it: the last chunk's 50-byte field ends in NULs
    mav = mavlink2.MAVLink(None)
    frame = mav.statustext_encode(mavlink2.MAV_SEVERITY_WARNING, cs[1].text, cs[1].id, cs[1].chunk_seq).pack(mav)
    decoded = mavlink2.MAVLink(None).decode(bytearray(frame))
    assert decoded.id == 42 and decoded.chunk_seq == 1 and decoded.text == text[50:]


def test_a_multiple_of_50_ends_with_an_empty_chunk_and_reassembles_whole():
    text = "a" * 50 + "b" * 50
    cs = chunks(text, 3)
    assert [len(c.text) for c in cs] == [50, 50, 0]
    r = Reassembly()
    got = [r.add(1, c.id, c.chunk_seq, c.text.ljust(CHUNK_CHARS, b"\0")) for c in cs]
    assert got == [None, None, text]


def test_ids_wrap_and_never_become_zero():
    assert next_id(0) == 1 and next_id(65535) == 1 and next_id(41) == 42


def test_an_overlong_text_is_cut_with_an_ellipsis():
    cs = chunks("z" * 1000, 1)
    whole = b"".join(c.text for c in cs)
    assert len(cs) == 8 and len(whole) == 399 and whole.endswith(b"...")
