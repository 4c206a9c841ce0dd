"""Learned durations: the hierarchical model by hand, every agent of any team, the store."""

import math

import pytest

from heron.agents import Team, default_human, default_robot
from heron.data_tables import data_table
from heron.learning import CalibrationStore, Gaussian, HierarchicalLearner, NullLearner

# Defaults of data/duration_priors.yaml: kind sd 0.45, verb sd 0.4, human agent sd 0.1, noise sd 0.1,
# slope sd 1.0 about a pivot of 5 s (a person) and 8 s (a robot).
K, V, A, N, SL = 0.45**2, 0.4**2, 0.1**2, 0.1**2, 1.0**2
S = K + V + A  # prior variance of log(actual / estimate) of a person's manipulation verb at the pivot
HP, RP = 5.0, 8.0  # estimates at the pivots: the slope's weight log(estimate / pivot) is 0


def team(humans: int = 1, robots: int = 1) -> Team:
    hs = [default_human("human" if humans == 1 else f"human{i + 1}") for i in range(humans)]
    rs = [default_robot("robot" if robots == 1 else f"robot{i + 1}") for i in range(robots)]
    return Team(agents=(*hs, *rs))


def test_one_observation_by_hand():
    learner = HierarchicalLearner.for_team(team())
    learner.observe("put_in_Tomato_in_Bowl", "human", "put_in", estimate=HP, actual=2 * HP)
    y = math.log(2.0)
    # k + v + a has prior variance S; one report of noise N moves it by S / (S + N) of y,
    # and the three parameters share the move in proportion to their prior variances.
    shrink = S / (S + N)  # 0.973856
    assert learner.factor("human", "put_in") == pytest.approx(math.exp(shrink * y), abs=1e-9)
    assert learner.factor("human", "put_in") == pytest.approx(1.9641, abs=1e-4)
    post = learner.posterior()
    assert post["kind/human"].mean == pytest.approx(shrink * y * K / S, abs=1e-9)
    assert post["verb/human/put_in"].mean == pytest.approx(shrink * y * V / S, abs=1e-9)
    assert post["agent/human"].mean == pytest.approx(shrink * y * A / S, abs=1e-9)
    # Posterior variance of v after one observation x = (1, 1, 1): V - V^2 / (S + N).
    assert post["verb/human/put_in"].sd == pytest.approx(math.sqrt(V - V**2 / (S + N)), abs=1e-9)
    # A manipulation verb not seen yet moves by the kind and agent factors (1.4697), a cooking
    # verb (no kind factor: recipe times) by the agent factor only; the robot not at all.
    assert learner.factor("human", "pickup") == pytest.approx(math.exp(shrink * y * (K + A) / S), abs=1e-9)
    assert learner.factor("human", "pickup") == pytest.approx(1.4697, abs=1e-4)
    assert learner.factor("human", "heat") == pytest.approx(math.exp(shrink * y * A / S), abs=1e-9)
    assert learner.factor("robot", "put_in") == 1.0


def test_a_verb_factor_is_shared_by_agents_of_a_kind_and_no_agent_is_special():
    learner = HierarchicalLearner.for_team(team(2, 2))
    learner.observe("t1", "human1", "put_in", HP, 2 * HP)
    y = math.log(2.0)
    move = S / (S + N) * y
    assert learner.factor("human2", "put_in") == pytest.approx(math.exp(move * (K + V) / S), abs=1e-9)
    assert learner.factor("human2", "put_in") == pytest.approx(1.9288, abs=1e-4)
    assert learner.factor("robot1", "put_in") == 1.0 == learner.factor("robot2", "put_in")
    # The same observation on a robot teaches that robot's kind, not the humans.
    learner.observe("t2", "robot2", "pickup", RP, RP / 2)
    r = K + V + 0.05**2
    s = r / (r + N) * math.log(0.5)
    assert learner.factor("robot2", "pickup") == pytest.approx(math.exp(s), abs=1e-9)
    assert learner.factor("robot1", "pickup") == pytest.approx(math.exp(s * (K + V) / r), abs=1e-9)
    assert learner.factor("robot1", "put_in") == pytest.approx(math.exp(s * K / r), abs=1e-9)
    assert learner.factor("human1", "pickup") == pytest.approx(math.exp(move * (K + A) / S), abs=1e-9)


def test_a_later_observation_of_the_same_task_replaces_the_earlier():
    """A xi1 report is refined by the finish: the task counts once."""
    a, b = HierarchicalLearner.for_team(team()), HierarchicalLearner.for_team(team())
    a.observe("t1", "human", "open", 2.0, 9.0)
    a.observe("t1", "human", "open", 2.0, 4.0)
    b.observe("t1", "human", "open", 2.0, 4.0)
    assert a.factor("human", "open") == b.factor("human", "open")
    assert a.counts() == {"kind/human": 1, "verb/human/open": 1, "agent/human": 1, "slope/human": 1}


def test_the_slope_by_hand_a_long_estimate_of_a_flat_time_is_trusted_less():
    """One put estimated at twice the pivot that took the pivot's time: the row is
    (1, 1, 1, x) with x = log 2; the prior variance of its sum is S + x^2 SL."""
    learner = HierarchicalLearner.for_team(team())
    x, y = math.log(2.0), math.log(0.5)
    learner.observe("t1", "human", "put_in", 2 * HP, HP)
    total = S + x * x * SL
    post = learner.posterior()
    assert post["slope/human"].mean == pytest.approx(SL * x * y / (total + N), abs=1e-12)
    assert post["slope/human"].mean == pytest.approx(-0.5568, abs=1e-4)  # negative: flatter than estimated
    # The same estimate again: the fitted share of y; at the pivot the slope adds nothing;
    # four times the pivot: the slope's move doubles (weight log 4), the rest stays.
    at = {est: math.log(learner.factor("human", "put_in", est)) for est in (2 * HP, HP, 4 * HP)}
    assert at[2 * HP] == pytest.approx(total / (total + N) * y, abs=1e-12)
    assert at[HP] == pytest.approx(S / (total + N) * y, abs=1e-12)
    assert at[4 * HP] - at[HP] == pytest.approx(2 * (at[2 * HP] - at[HP]), abs=1e-12)
    # Cooking and slicing are not manipulation verbs of the kind: no slope, whatever the estimate.
    assert learner.factor("human", "heat", 4 * HP) == learner.factor("human", "heat")


def test_many_observations_converge_to_the_truth():
    learner = HierarchicalLearner.for_team(team())
    for i in range(200):
        learner.observe(f"t{i}", "human", "put_in", 2.5, 5.97)
    assert learner.factor("human", "put_in", 2.5) * 2.5 == pytest.approx(5.97, rel=0.01)


def test_the_slope_learns_that_a_time_does_not_follow_the_estimate():
    """Puts estimated from 4 to 16 s (the carry) that all take 6 s: after them a 12 s
    estimate is planned near 6 s, which one factor for every put cannot do."""
    learner = HierarchicalLearner.for_team(team(1, 1))
    for i, est in enumerate((4.0, 6.0, 9.0, 12.0, 16.0) * 4):
        learner.observe(f"t{i}", "robot", "put_in", est, 6.0)
    assert learner.posterior()["slope/robot"].mean < -0.8
    assert learner.factor("robot", "put_in", 12.0) * 12.0 == pytest.approx(6.0, rel=0.1)
    assert learner.factor("robot", "put_in", 4.0) * 4.0 == pytest.approx(6.0, rel=0.1)


def test_null_learner_learns_nothing():
    null = NullLearner()
    null.observe("t", "human", "open", 1.0, 3.0)
    assert null.factor("human", "open") == 1.0 and null.posterior() == {}


def test_store_round_trip_with_drift(tmp_path):
    store = CalibrationStore(tmp_path / "cal.sqlite")
    learner = HierarchicalLearner.for_team(team())
    learner.observe("t1", "human", "put_in", 2.5, 5.0)
    assert store.update(learner) == 4
    rows = {(r[0], r[1]): r for r in store.rows()}
    assert set(rows) == {("human", "put_in"), ("human", "*"), ("human", "**"), ("human", "*slope")}
    assert rows["human", "*"][2] == "human" and rows["human", "*"][5] == 1  # one observation
    post = learner.posterior()
    priors = store.priors()
    # Verb factors carry over as they are; a person's own factor widens by the day-to-day drift 0.1.
    assert priors["verb/human/put_in"] == post["verb/human/put_in"]
    assert priors["kind/human"] == post["kind/human"]
    assert priors["slope/human"] == post["slope/human"] and post["slope/human"].mean != 0
    assert priors["agent/human"].mean == pytest.approx(post["agent/human"].mean)
    assert priors["agent/human"].sd == pytest.approx(math.sqrt(post["agent/human"].sd ** 2 + 0.01))
    # The next session starts where this one ended.
    nxt = HierarchicalLearner.for_team(team(), priors)
    for est in (None, 2.5, 12.0):
        expected = learner.factor("human", "put_in", est)
        assert nxt.factor("human", "put_in", est) == pytest.approx(expected, abs=1e-9)
    store.update(nxt)  # nothing observed: nothing changes
    assert {(r[0], r[1]): r[5:] for r in store.rows()} == {k: r[5:] for k, r in rows.items()}
    assert store.reset("human") == 4 and store.rows() == []


def test_store_in_a_bad_place_is_a_clear_error(tmp_path):
    from heron.learning import CalibrationError

    (tmp_path / "file").write_text("x")
    with pytest.raises(CalibrationError, match="--store"):
        CalibrationStore(tmp_path / "file" / "cal.sqlite")


def test_prior_override_is_used():
    learner = HierarchicalLearner.for_team(
        team(), {"verb/robot/pickup": Gaussian(mean=math.log(0.5), sd=0.01)}
    )
    assert learner.factor("robot", "pickup") == pytest.approx(0.5)


def test_a_slope_prior_mean_by_hand():
    """With a prior slope mean m, an estimate e is planned at t = 0 as e x (e / pivot)^m
    (m = -0.5: sqrt(e x pivot)); cooking is not moved. One observation at twice the pivot
    then moves the slope from m by its share of what the prior did not predict."""
    m = -0.5
    table = {**data_table("duration_priors.yaml"), "slope_mean": {"human": m, "robot": m}}
    learner = HierarchicalLearner(kinds={"human": "human", "robot": "robot"}, table=table)
    for est in (2.0, HP, 20.0):
        assert learner.factor("human", "put_in", est) * est == pytest.approx(math.sqrt(est * HP), abs=1e-12)
    assert learner.factor("robot", "pickup", 18.0) * 18.0 == pytest.approx(math.sqrt(18.0 * RP), abs=1e-12)
    assert learner.factor("human", "heat", 4 * HP) == 1.0
    x, y = math.log(2.0), math.log(0.5)
    learner.observe("t1", "human", "put_in", 2 * HP, HP)
    total = S + x * x * SL
    surprise = y - m * x  # what the prior's -0.5 x log 2 did not predict
    expected = m + SL * x * surprise / (total + N)
    assert learner.posterior()["slope/human"].mean == pytest.approx(expected, abs=1e-12)
