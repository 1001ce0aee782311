"""The panel's hearing recall by context, on note lists whose answers are known."""

from cocreation.hearing import CONTEXTS, heard_by_context, heard_not_struck, hearing_table, note_context

HUMAN = [(0.0, "C4"), (1.0, "G4"), (2.0, "E4")]


def test_each_struck_note_gets_the_first_context_that_fits():
    struck = [(1.05, "G4"), (2.05, "D4"), (2.5, "D4"), (4.0, "A4")]
    assert [note_context(i, struck, HUMAN) for i in range(len(struck))] == ["unison", "collision", "re-strike", "free"]
    assert note_context(0, [(1.5, "G4")], HUMAN) == "re-strike"  # the human's own G4 still rings
    assert note_context(0, [(3.5, "G4")], HUMAN) == "free"  # rung out


def test_a_note_is_heard_only_at_its_own_pitch_and_time():
    struck = [(2.5, "D4"), (4.0, "A4"), (5.0, "B4")]
    heard = [(2.52, "D4"), (4.0, "G4"), (5.3, "B4")]  # the right note; the wrong pitch; too late
    counts = heard_by_context(struck, heard, HUMAN)
    assert counts["free"] == (1, 3) and set(counts) == set(CONTEXTS)


def test_the_table_sums_clips_per_performer():
    a = heard_by_context([(4.0, "A4")], [(4.0, "A4")], HUMAN)
    b = heard_by_context([(4.0, "A4"), (1.0, "G4")], [], HUMAN)
    rows = {r["performer"]: r for r in hearing_table([("expert", a, 0), ("gmp", b, 1), ("expert", a, 2)])}
    assert rows["expert"]["clips"] == 2 and rows["expert"]["recall"] == 1.0 and rows["expert"]["free"] == (2, 2)
    assert rows["expert"]["heard_not_struck"] == 2 and rows["gmp"]["heard_not_struck"] == 1
    assert rows["gmp"]["recall"] == 0.0 and rows["gmp"]["unison"] == (0, 1) and rows["gmp"]["struck"] == 2
    assert hearing_table([]) == []


def test_a_heard_note_is_unstruck_only_when_nothing_sounded_it():
    sounded = [(1.0, "G4"), (2.0, "E4"), (2.01, "F4")]  # a strike on E4 that clinked F4
    assert heard_not_struck([(1.05, "G4"), (2.03, "F4"), (3.0, "A4"), (1.3, "G4")], sounded) == 2
