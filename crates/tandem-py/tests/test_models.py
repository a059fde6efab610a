"""Models: by name, from files and text in every format, from numpy arrays (dense, CSR and
scipy-like), their tables as arrays, writing, pickling, and errors with their place."""

import pickle

import numpy as np
import pytest

import tandem
from conftest import DATA

# Tiger by hand: T[a, s, s'], O[a, s', z], R[s, a].
T = np.array(
    [
        [[1.0, 0.0], [0.0, 1.0]],
        [[0.5, 0.5], [0.5, 0.5]],
        [[0.5, 0.5], [0.5, 0.5]],
    ]
)
O = np.array(
    [
        [[0.85, 0.15], [0.15, 0.85]],
        [[0.5, 0.5], [0.5, 0.5]],
        [[0.5, 0.5], [0.5, 0.5]],
    ]
)
R = np.array([[-1.0, -100.0, 10.0], [-1.0, 10.0, -100.0]])
START = np.array([0.5, 0.5])
NAMES = dict(
    states=["tiger-left", "tiger-right"],
    actions=["listen", "open-left", "open-right"],
    observation_names=["tiger-left", "tiger-right"],
)


def test_the_embedded_scenarios_are_listed_and_load():
    assert tandem.scenarios()[0] == "paper"
    assert "grid-12" in tandem.scenarios()
    m = tandem.load("grid-3")
    assert (m.kind, m.name, m.horizon) == ("scenario", "grid-3", 200)
    # The numbers README.md quotes for grid-3: 3,532 states.
    assert m.num_states == 3532
    assert (m.num_actions, m.num_observations) == (5, 1)
    assert m.num_observed > 1 and not m.is_flat


def test_tiger_has_its_sizes_names_and_tables(tiger):
    assert (tiger.num_states, tiger.num_actions, tiger.num_observations) == (2, 3, 2)
    assert (tiger.num_observed, tiger.discount, tiger.kind) == (1, 0.95, "pomdp")
    assert tiger.state_names == NAMES["states"]
    assert tiger.action_names == NAMES["actions"]
    t = tiger.transitions()
    assert t.shape == (6, 2)
    assert t.indptr.dtype == np.int64 and t.data.dtype == np.float64
    # Row s·A + a: from tiger-left, listen stays, opening resets uniformly.
    np.testing.assert_array_equal(t.toarray(), T.transpose(1, 0, 2).reshape(6, 2))
    np.testing.assert_array_equal(tiger.observations().toarray(), O.transpose(1, 0, 2).reshape(6, 2))
    np.testing.assert_array_equal(tiger.rewards(), R)
    np.testing.assert_array_equal(tiger.initial(), START)
    np.testing.assert_array_equal(tiger.observed_starts(), [0, 2])


def test_dense_arrays_build_tiger(tiger):
    m = tandem.Model.from_arrays(T, O, R, 0.95, START, **NAMES)
    assert m == tiger
    assert m.kind == "arrays"
    # Without names the dynamics are the same (names are not in the fingerprint).
    anonymous = tandem.Model.from_arrays(T.tolist(), O, R, 0.95, START.tolist())
    assert anonymous.fingerprint == tiger.fingerprint
    assert anonymous != tiger


def test_sparse_rows_in_every_form_build_tiger(tiger):
    t, o = tiger.transitions(), tiger.observations()
    # tandem.CSR, as a model gives them.
    assert tandem.Model.from_arrays(t, o, R, 0.95, START, **NAMES) == tiger
    # scipy's constructor tuple (data, indices, indptr), indices as int32 as scipy keeps them.
    triple = lambda c: (c.data, c.indices.astype(np.int32), c.indptr)
    assert tandem.Model.from_arrays(triple(t), triple(o), R, 0.95, START, **NAMES) == tiger

    # Anything with indptr / indices / data / shape, rows in any order (scipy does not
    # promise sorted rows).
    class Unsorted:
        def __init__(self, c):
            self.shape = c.shape
            self.indptr = c.indptr
            self.indices = c.indices.copy()
            self.data = c.data.copy()
            for r in range(c.shape[0]):
                lo, hi = c.indptr[r], c.indptr[r + 1]
                self.indices[lo:hi] = self.indices[lo:hi][::-1]
                self.data[lo:hi] = self.data[lo:hi][::-1]

    assert tandem.Model.from_arrays(Unsorted(t), Unsorted(o), R, 0.95, START, **NAMES) == tiger


def test_every_model_gives_back_its_own_arrays(shared):
    for path in sorted(shared.glob("*.POMDP")) + sorted(shared.glob("*.pomdp")):
        m = tandem.load(str(path))
        back = tandem.Model.from_arrays(
            m.transitions(), m.observations(), m.rewards(), m.discount, m.initial()
        )
        assert back.fingerprint == m.fingerprint, path.name


@pytest.mark.parametrize(
    "change, message",
    [
        (dict(transitions=T[:, :, :1]), "T has shape [3, 2, 1]"),
        (dict(observations=O[:2]), "O has shape [2, 2, 2]"),
        (dict(transitions=T * 0.9), "the transition row T(s=tiger-left, a=listen, ·) sums to 0.9"),
        (dict(rewards=np.where(R == 10.0, np.nan, R)), "R(s=tiger-left, a=open-right) = NaN"),
        (dict(start=[0.5, 0.6]), "the initial distribution sums to 1.1"),
        (dict(start=[1.0]), "start has 1 probabilities for 2 states"),
        (dict(discount=1.5), "discount 1.5 is outside [0, 1]"),
        (dict(states=["left side", "right"]), '"left side" is not a name of the .pomdp format'),
        (dict(transitions="T"), "T must be a dense array of three dimensions"),
        (
            dict(transitions=(np.ones(6), np.zeros(6, dtype=float), np.arange(7))),
            "T: indices must be integers",
        ),
        (
            dict(transitions=(np.ones(6), np.zeros(6, dtype=int), np.arange(6))),
            "T: indptr has 6 entries; its 6 rows need 7",
        ),
    ],
)
def test_bad_arrays_are_refused_with_a_message(change, message):
    args = dict(transitions=T, observations=O, rewards=R, discount=0.95, start=START, **NAMES)
    args.update(change)
    with pytest.raises(tandem.Error) as e:
        tandem.Model.from_arrays(**args)
    assert message in str(e.value)


def test_tiger_pomdpx_loads_equal_to_tiger_pomdp(tiger):
    x = tandem.load(str(DATA / "tiger.pomdpx"))
    assert x.kind == "pomdpx"
    assert x.fingerprint == tiger.fingerprint


def test_a_factored_pomdpx_keeps_its_observed_variable():
    m = tandem.load(str(DATA / "treasure.pomdpx"))
    # robot (fully observed, 2 values) × treasure (hidden, 2 values).
    assert (m.num_observed, m.num_states, m.num_actions, m.num_observations) == (2, 4, 3, 2)
    assert m.observed_names == ["left", "right"]
    assert [m.hidden_len(x) for x in range(2)] == [2, 2]
    b = m.initial_belief()
    assert b.x == 0
    np.testing.assert_allclose(b.probs, [0.5, 0.5])


def test_a_scenario_file_and_its_text_load(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text(tandem.scenario("grid-3").replace('name = "grid-3"', 'name = "mine"'))
    from_file = tandem.load(str(path))
    assert from_file.kind == "scenario"
    assert from_file.fingerprint == tandem.load("grid-3").fingerprint
    assert tandem.Model.from_toml(path.read_text()).fingerprint == from_file.fingerprint
    # os.PathLike works as a path.
    assert tandem.load(path).fingerprint == from_file.fingerprint


def test_a_bad_pomdp_file_names_the_file_line_and_column(tmp_path):
    path = tmp_path / "bad.pomdp"
    path.write_text("discount: 0.95\nvalues: reward\nstates 2\n")
    with pytest.raises(tandem.Error) as e:
        tandem.load(str(path))
    err = e.value
    assert str(err).startswith(f"{path} is not a valid .pomdp file: line 3, column 8: ")
    assert (err.file, err.line, err.column) == (str(path), 3, 8)


def test_a_bad_pomdpx_file_names_the_line_column_and_variable(tmp_path):
    text = (DATA / "tiger.pomdpx").read_text().replace(
        "<Parent>action_agent tiger_0</Parent>", "<Parent>action_agent tigre_0</Parent>", 1
    )
    path = tmp_path / "bad.pomdpx"
    path.write_text(text)
    with pytest.raises(tandem.Error) as e:
        tandem.load(str(path))
    err = e.value
    assert "is not a valid .pomdpx file: line" in str(err) and "tigre_0" in str(err)
    assert str(err).endswith("<Parent> names `tigre_0`, which is not a declared variable")
    # The line and column point into the <Parent> element that names it.
    assert err.file == str(path)
    assert "tigre_0" in text.splitlines()[err.line - 1][err.column - 1 :]


def test_a_bad_scenario_file_names_its_line_and_column(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('name = "x"\nwidth = 5\nheight = five\n')
    with pytest.raises(tandem.Error) as e:
        tandem.load(str(path))
    assert str(e.value).startswith(f"{path} is not a valid scenario: ")
    assert (e.value.line, e.value.column) == (3, 10)


def test_names_and_missing_files_have_the_command_lines_messages():
    with pytest.raises(tandem.Error, match=r"^`papr` is neither an embedded scenario \(did you mean `paper`\?\)"):
        tandem.load("papr")
    with pytest.raises(tandem.Error, match="^cannot read no/such.pomdp: no such file$") as e:
        tandem.load("no/such.pomdp")
    assert (e.value.file, e.value.line) == ("no/such.pomdp", None)
    with pytest.raises(tandem.Error, match="could need up to .* more than the limit of 1.0 MB"):
        tandem.load("grid-12", max_memory="1M")
    assert issubclass(tandem.Error, Exception)


def test_models_pickle_through_their_own_formats(tiger, paper):
    for m in [tiger, paper, tandem.load(str(DATA / "treasure.pomdpx")),
              tandem.Model.from_arrays(T, O, R, 0.95, START)]:
        back = pickle.loads(pickle.dumps(m))
        assert back == m and back.kind == m.kind and back.name == m.name
        assert back.fingerprint == m.fingerprint


def test_a_pickle_that_rebuilds_another_model_is_refused(tiger):
    fn, (kind, text, label, fingerprint) = tiger.__reduce__()
    with pytest.raises(tandem.Error, match="does not rebuild to the same model"):
        fn(kind, text.replace("0.85", "0.8", 1).replace("0.15", "0.2", 1), label, fingerprint)


def test_models_write_every_format_and_read_back(tmp_path, tiger):
    for name in ["t.pomdp", "t.pomdpx"]:
        tiger.save(tmp_path / name)
        assert tandem.load(str(tmp_path / name)).fingerprint == tiger.fingerprint
    grid = tandem.load("grid-3")
    grid.save(tmp_path / "g.toml")
    assert tandem.load(str(tmp_path / "g.toml")).fingerprint == grid.fingerprint
    # A scenario exported as .pomdp is the flat view: every (x, y) a state, x' observed.
    grid.save(tmp_path / "g.pomdp")
    flat = tandem.load(str(tmp_path / "g.pomdp"))
    assert flat.num_states == grid.num_states and flat.num_observed == 1
    with pytest.raises(tandem.Error, match="is not a scenario"):
        tiger.to_string("toml")
    with pytest.raises(tandem.Error, match="say format="):
        tiger.save(tmp_path / "t.txt")
