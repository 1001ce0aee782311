"""Co-creation claims and the expert-consistency check on scores whose answers are known."""

import pytest

from cocreation.claims import clip_scores, cocreation_claims

SESSIONS = [f"s{i}" for i in range(8)]


def _scores(gmp_anchored=70.0, gmp_unanchored=60.0, dp=50.0, expert=65.0):
    scores = {}
    for i, s in enumerate(SESSIONS):
        wobble = (i % 3) - 1.0
        scores[("gmp", "anchored", s)] = gmp_anchored + wobble
        scores[("gmp", "unanchored", s)] = gmp_unanchored - wobble
        for q in ("anchored", "unanchored"):
            scores[("diffusion", q, s)] = dp + wobble
            scores[("expert", q, s)] = expert + wobble
            scores[("control:flail", q, s)] = 10.0
    return scores


def _clean(scores, value=True):
    return dict.fromkeys(scores, value)


def test_claims_pair_the_same_plans_and_carry_their_source():
    scores = _scores()
    out = cocreation_claims(scores, _clean(scores), {"diffusion": "Diffusion Policy"}, "computational raters (proxy)", 500)
    claims = {c["claim"]: c for c in out["claims"]}
    anchoring = claims["Anchored planner rated above the unanchored one (GMP performing)"]
    assert anchoring["n_pairs"] == 8 and anchoring["ci95"][0] > 0 and anchoring["source"] == "computational raters (proxy)"
    gmp_vs_dp = claims["GMP's performances rated above Diffusion Policy's (same plans)"]
    assert gmp_vs_dp["n_pairs"] == 16 and gmp_vs_dp["mean"] == pytest.approx(15.0, abs=1.0) and gmp_vs_dp["ci95"][0] > 0
    assert not any("control" in c["claim"] for c in out["claims"])  # controls are no policy


def test_a_policy_rated_above_the_expert_on_clean_plans_fails_the_consistency_check():
    scores = _scores(gmp_anchored=80.0, gmp_unanchored=80.0, expert=65.0)
    check = {c["policy"]: c for c in cocreation_claims(scores, _clean(scores), {}, "proxy", 500)["consistency"]}
    assert not check["gmp"]["passed"] and check["gmp"]["mean"] > 10 and check["diffusion"]["passed"]
    assert "expert" not in check
    only_expert_clean = {k: k[0] == "expert" for k in scores}  # nothing the policies played was clean: nothing to compare
    assert cocreation_claims(scores, only_expert_clean, {}, "proxy", 200)["consistency"] == []


def test_a_clip_score_is_the_mean_of_all_its_ratings():
    ratings = [{"clip_id": "a", "score": 40.0}, {"clip_id": "a", "score": 60.0}, {"clip_id": "b", "score": 10.0}]
    scores = clip_scores(ratings, {"a": "gmp|anchored|semantic", "b": "expert|anchored|semantic"}, {"a": "s0", "b": "s0"})
    assert scores == {("gmp", "anchored", "s0"): 50.0, ("expert", "anchored", "s0"): 10.0}
