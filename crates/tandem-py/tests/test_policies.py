"""Policies: tandem's policy files and SARSOP's .policy files read for a model, their
actions and values, alpha vectors as arrays, writing both formats, refusals, pickling."""

import pickle

import numpy as np
import pytest

import tandem

# A SARSOP policy for Tiger as pomdpsol writes one, with a sparse vector (the entry left
# out is 0). By hand: at b = (0.5, 0.5), listen's vector gives -39.05 and open-left's -6.25.
TIGER_SARSOP = """<?xml version="1.0" encoding="ISO-8859-1"?>
<Policy version="0.1" type="value" model="tiger">
<AlphaVector vectorLength="2" numObsValue="1" numVectors="2">
<Vector action="0" obsValue="0">-81.6 3.5 </Vector>
<SparseVector action="1" obsValue="0"><Entry>1 -12.5</Entry></SparseVector>
</AlphaVector> </Policy>
"""


def test_a_sarsop_file_reads_to_its_vectors(tmp_path, tiger):
    path = tmp_path / "tiger.policy"
    path.write_text(TIGER_SARSOP)
    p = tandem.Policy.load(path, tiger)
    assert (p.solver, p.kind, p.report) == ("sarsop-file", "alpha vectors", None)
    actions, values = p.alpha_vectors()
    np.testing.assert_array_equal(actions, [0, 1])
    np.testing.assert_array_equal(values, [[-81.6, 3.5], [0.0, -12.5]])
    b = tiger.initial_belief()
    assert p.value(b) == pytest.approx(-6.25, abs=1e-12)
    assert p.action(b) == 1
    # Certain of the tiger on the right, listen's vector is the better (3.5 > -12.5).
    assert p.action(tandem.Belief(tiger, [0.0, 1.0])) == 0


def test_a_sarsop_file_for_another_model_is_refused_with_its_place(tmp_path, tiger, shared):
    path = tmp_path / "tiger.policy"
    path.write_text(TIGER_SARSOP)
    other = tandem.load(str(shared / "4x3.95.POMDP"))
    with pytest.raises(tandem.Error) as e:
        tandem.Policy.load(path, other)
    assert str(e.value).startswith(
        f"cannot use the policy {path}: not a SARSOP policy for this model: line "
    )
    assert (e.value.file, e.value.line) == (str(path), 3)
    bad = tmp_path / "bad.policy"
    bad.write_text(TIGER_SARSOP.replace('action="1"', 'action="3"'))
    with pytest.raises(tandem.Error, match=r"line 5, column \d+: .*action 3"):
        tandem.Policy.load(bad, tiger)
    nan = tmp_path / "nan.policy"
    nan.write_text(TIGER_SARSOP.replace("-81.6", "nan"))
    with pytest.raises(tandem.Error, match="line 4"):
        tandem.Policy.load(nan, tiger)


def test_a_tandem_policy_file_acts_as_the_command_line_solved_it(cli_solve, tiger, tiger_path):
    path, report = cli_solve(str(tiger_path), "qmdp", "--epsilon", "1e-9")
    p = tandem.Policy.load(path, tiger)
    assert (p.solver, p.kind) == ("qmdp", "alpha vectors")
    b0 = tiger.initial_belief()
    assert p.value(b0) == report["value_b0"]
    assert report["value_b0"] == pytest.approx(189.0, abs=1e-7)
    assert p.action(b0) == 0  # listen
    actions, values = p.alpha_vectors()
    # QMDP keeps one vector per action: its Q-values.
    np.testing.assert_array_equal(actions, [0, 1, 2])
    assert values.shape == (3, 2)
    assert max(values @ b0.probs) == p.value(b0)


def test_a_policy_written_as_sarsop_reads_back_to_the_same_vectors(tmp_path, cli_solve, paper):
    path, _ = cli_solve("paper", "qmdp")
    p = tandem.Policy.load(path, paper)
    out = tmp_path / "paper-sarsop.policy"
    p.save(out, format="sarsop")
    back = tandem.Policy.load(out, paper)
    assert back.solver == "sarsop-file"
    b0 = paper.initial_belief()
    assert back.value(b0) == p.value(b0)
    for x in [0, 1, paper.num_observed - 1]:
        a1, v1 = p.alpha_vectors(x)
        a2, v2 = back.alpha_vectors(x)
        np.testing.assert_array_equal(a1, a2)
        np.testing.assert_array_equal(v1, v2)
    # And the tandem format reads back as itself.
    p.save(tmp_path / "again.policy")
    assert (tmp_path / "again.policy").read_bytes() == path.read_bytes()


def test_a_tandem_policy_for_another_model_is_refused(cli_solve, tiger, shared):
    path, _ = cli_solve("paper", "qmdp")
    with pytest.raises(tandem.Error, match=f"^cannot use the policy {path}: .*another model"):
        tandem.Policy.load(path, tiger)


def test_policies_without_vectors_say_so(cli_solve, paper):
    path, _ = cli_solve("paper", "mmdp")
    p = tandem.Policy.load(path, paper)
    assert p.kind == "joint-action table"
    with pytest.raises(tandem.Error, match="has no alpha vectors"):
        p.alpha_vectors()
    with pytest.raises(tandem.Error, match="no alpha vectors to write as a SARSOP policy"):
        p.save("never-written.policy", format="sarsop")


def test_a_belief_of_another_model_is_refused(cli_solve, tiger, paper):
    path, _ = cli_solve("paper", "qmdp")
    p = tandem.Policy.load(path, paper)
    with pytest.raises(tandem.Error, match="the belief is of .*tiger.95.POMDP, but the policy acts on paper"):
        p.action(tiger.initial_belief())


def test_policies_pickle_through_their_files(tmp_path, cli_solve, tiger, tiger_path):
    path, _ = cli_solve(str(tiger_path), "qmdp")
    sarsop = tmp_path / "t.policy"
    sarsop.write_text(TIGER_SARSOP)
    b = tandem.Belief(tiger, [0.3, 0.7])
    for p in [tandem.Policy.load(path, tiger), tandem.Policy.load(sarsop, tiger)]:
        back = pickle.loads(pickle.dumps(p))
        assert (back.solver, back.kind) == (p.solver, p.kind)
        assert back.model == tiger
        assert (back.action(b), back.value(b)) == (p.action(b), p.value(b))
