import pytest

from pipeline.sim.config import ContactConfig
from pipeline.sim.contacts import ContactEvent
from pipeline.sim.outcome import assess_strike

CFG = ContactConfig()


def ev(kind, tube, t, impulse=0.02, arm="left", muted=False, other=-1):
    return ContactEvent(kind, arm, tube, other, t, t + 0.004, impulse, (0.0, 0.0, 0.0), 0.5, 0.6, muted)


@pytest.mark.parametrize(
    "events, reason",
    [
        ([ev("strike", 3, 0.5)], "ok"),
        ([ev("strike", 3, 0.5), ev("tube_tube", 3, 0.7, arm="", other=4)], "ok"),  # neighbours may clink
        ([], "no_contact"),
        ([ev("strike", 2, 0.4), ev("strike", 3, 0.5)], "wrong_tube_first"),
        ([ev("mute", 3, 0.5)], "muted"),
        ([ev("strike", 3, 0.5, muted=True)], "muted"),
        ([ev("strike", 3, 0.5), ev("mute", 3, 1.1)], "muted"),
        ([ev("strike", 3, 0.5, impulse=0.001)], "too_weak"),
        ([ev("strike", 3, 0.5, impulse=1.0)], "too_hard"),
        ([ev("strike", 3, 0.5), ev("strike", 3, 0.6)], "double_strike"),
        ([ev("strike", 3, 0.5), ev("strike", 4, 0.6, arm="right")], "other_tube_touched"),
        ([ev("strike", 3, 0.5), ev("frame", -1, 0.3)], "frame_contact"),
        ([ev("strike", 3, 0.5), ev("occluder", 2, 0.3)], "occluder_contact"),
    ],
)
def test_assess_strike_reasons(events, reason):
    outcome = assess_strike(events, target_tube=3, config=CFG)
    assert outcome.reason == reason and outcome.success == (reason == "ok")
