"""Beliefs: Tiger's hand-checked updates, names or indices, branches, refusals, pickling,
and the MOMDP case where x' is the evidence."""

import pickle

import numpy as np
import pytest

import tandem


def test_listening_on_tiger_moves_the_belief_by_the_sensor_accuracy(tiger):
    b0 = tiger.initial_belief()
    assert (b0.x, len(b0)) == (0, 2)
    b1 = b0.update("listen", z="tiger-left")
    np.testing.assert_allclose(b1.probs, [0.85, 0.15], rtol=0, atol=1e-12)
    # Twice: 0.85² / (0.85² + 0.15²).
    b2 = b1.update(0, 0, 0)
    np.testing.assert_allclose(b2.probs[0], 0.85**2 / (0.85**2 + 0.15**2), atol=1e-12)
    # Opening a door resets the tiger uniformly.
    np.testing.assert_allclose(b2.update("open-left", z=1).probs, [0.5, 0.5], atol=1e-12)


def test_branches_are_the_outcomes_with_their_probabilities(tiger):
    b = tandem.Belief(tiger, [0.85, 0.15])
    branches = b.branches("listen")
    assert [(x, z) for x, z, _, _ in branches] == [(0, 0), (0, 1)]
    p_left = 0.85 * 0.85 + 0.15 * 0.15
    assert branches[0][2] == pytest.approx(p_left, abs=1e-12)
    assert sum(p for _, _, p, _ in branches) == pytest.approx(1.0, abs=1e-12)
    assert branches[0][3] == b.update("listen", z=0)
    assert b.expected_reward("open-left") == pytest.approx(0.85 * -100 + 0.15 * 10)


def test_bad_beliefs_and_updates_are_refused(tiger):
    with pytest.raises(tandem.Error, match="sum to 1"):
        tandem.Belief(tiger, [0.5, 0.6])
    with pytest.raises(tandem.Error, match="does not fit observed part 0"):
        tandem.Belief(tiger, [1.0])
    b = tiger.initial_belief()
    with pytest.raises(tandem.Error, match='the model has no action named "jump"'):
        b.update("jump", z=0)
    with pytest.raises(tandem.Error, match=r"observation 7 is out of range \(the model has 2\)"):
        b.update("listen", z=7)
    with pytest.raises(tandem.Error, match="z is needed"):
        b.update("listen")
    # A perfect sensor: after hearing the tiger on the right it cannot be on the left.
    sure = tandem.Model.from_arrays(
        np.array([np.eye(2)] * 3), np.array([np.eye(2)] * 3), np.zeros((2, 3)), 0.9, [1.0, 0.0]
    )
    with pytest.raises(tandem.Error, match="has probability 0"):
        sure.initial_belief().update(0, z=1)


def test_in_the_mission_x_prime_is_the_evidence(paper):
    b0 = paper.initial_belief()
    assert len(b0) == paper.hidden_len(b0.x)
    branches = b0.branches("wait")
    assert sum(p for _, _, p, _ in branches) == pytest.approx(1.0, abs=1e-12)
    x1, z1, _, after = branches[0]
    assert after == b0.update("wait", x1)  # a single observation: z may be left out
    with pytest.raises(tandem.Error, match="x is needed"):
        b0.update("wait")


def test_beliefs_pickle_with_their_model(tiger):
    b = tiger.initial_belief().update("listen", z=1)
    back = pickle.loads(pickle.dumps(b))
    assert back == b and back.model == tiger
