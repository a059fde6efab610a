"""The output rule as one table (``fixtures/outputs.toml``, which the command line's tests
run too): every kind of output path against Python's writers, ``Model.save`` and
``Policy.save``. A save replaces only what it was asked to, keeps modes and links, writes
into FIFOs and devices without replacing them, and refuses read-only files, directories and
the model's own file, leaving them exactly as they were."""

import os
import stat
import threading
from pathlib import Path

import pytest
import tomllib

import tandem

TABLE = tomllib.loads(
    (Path(__file__).resolve().parents[3] / "fixtures" / "outputs.toml").read_text()
)


def on_disk(path):
    """What a path is: its kind and mode, where a link points, a regular file's bytes."""
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return "absent"
    if stat.S_ISLNK(st.st_mode):
        return f"link to {os.readlink(path)}"
    if stat.S_ISREG(st.st_mode):
        return f"file {stat.S_IMODE(st.st_mode):o} {Path(path).read_bytes()!r}"
    return f"{stat.S_IFMT(st.st_mode):o} {stat.S_IMODE(st.st_mode):o}"


def make_file(path, mode):
    Path(path).write_bytes(b"old bytes")
    os.chmod(path, mode)


def prepare(d, kind):
    """The output path of `kind` in `d`, and the paths a refusal must keep; None when the
    kind cannot be made here (a device node without the permission to make one)."""
    out = d / "out"
    setup = kind["setup"]
    if setup == "none":
        return "out", []
    if setup == "file 640":
        make_file(out, 0o640)
        return "out", []
    if setup == "file 444":
        make_file(out, 0o444)
        return "out", [out]
    if setup in ("link to file 600", "link to file 400"):
        make_file(d / "target", 0o600 if setup.endswith("600") else 0o400)
        os.symlink("target", out)
        return "out", [out, d / "target"]
    if setup == "dangling link":
        os.symlink("made", out)
        return "out", []
    if setup == "fifo":
        os.mkfifo(out)
        return "out", []
    if setup in ("device", "full device"):
        # A device node of our own in the scratch directory, never one of the system's: the
        # null device's numbers, or the full device's.
        minor = 3 if setup == "device" else 7
        try:
            os.mknod(out, stat.S_IFCHR | 0o666, os.makedev(1, minor))
        except PermissionError:
            return None
        assert stat.S_ISCHR(os.lstat(out).st_mode)
        return "out", [out]
    if setup == "directory":
        out.mkdir()
        return "out", [out]
    if setup == "trailing slash":
        return "out/", [out]
    if setup == "missing directory":
        return "no-such-dir/out", [d / "no-such-dir"]
    if setup == "link loop":
        os.symlink("loop-b", d / "loop-a")
        os.symlink("loop-a", d / "loop-b")
        return "loop-a", [d / "loop-a", d / "loop-b"]
    if setup == "input":
        return "tiger.pomdp", [d / "tiger.pomdp"]
    if setup == "link to input":
        os.symlink("tiger.pomdp", out)
        return "out", [out, d / "tiger.pomdp"]
    raise AssertionError(f"unknown setup {setup}")


WRITERS = {
    "Model.save": lambda model, policy, path: model.save(path, format="pomdp"),
    "Policy.save": lambda model, policy, path: policy.save(path),
}


@pytest.mark.parametrize("writer", sorted(WRITERS))
@pytest.mark.parametrize("kind", TABLE["kind"], ids=lambda k: k["name"])
def test_every_output_kind_follows_the_one_rule(tmp_path, monkeypatch, tiger_path, writer, kind):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "tiger.pomdp").write_bytes(tiger_path.read_bytes())
    model = tandem.load("tiger.pomdp")
    policy = tandem.solve(model, "qmdp")
    write = WRITERS[writer]
    reference_dir = tmp_path / "reference"
    reference_dir.mkdir()
    write(model, policy, str(reference_dir / "fresh"))
    expected = (reference_dir / "fresh").read_bytes()
    prepared = prepare(tmp_path, kind)
    if prepared is None:
        if os.environ.get("CI"):
            pytest.fail("cannot make a device node (the tests run as root in CI)")
        pytest.skip("no permission to make a device node here")
    out, kept = prepared
    before = [on_disk(p) for p in kept]
    input_before = on_disk(tmp_path / "tiger.pomdp")
    got = {}
    reader = None
    if kind["setup"] == "fifo":
        reader = threading.Thread(
            target=lambda: got.setdefault("bytes", (tmp_path / "out").read_bytes())
        )
        reader.start()
    try:
        if kind["outcome"] == "written":
            write(model, policy, out)
        else:
            with pytest.raises(tandem.Error) as e:
                write(model, policy, out)
            assert kind["message"] in str(e.value)
    finally:
        if reader is not None:
            if reader.is_alive() and kind["outcome"] != "written":
                open(tmp_path / "out", "wb").close()
            reader.join()
    assert on_disk(tmp_path / "tiger.pomdp") == input_before
    if kind["outcome"] == "refused":
        assert [on_disk(p) for p in kept] == before
    else:
        target = {
            "link to file 600": tmp_path / "target",
            "dangling link": tmp_path / "made",
        }.get(kind["setup"], tmp_path / "out")
        if reader is not None:
            assert got["bytes"] == expected
        elif kind["setup"] != "device":
            assert target.read_bytes() == expected
        st = os.lstat(tmp_path / "out")
        for keep in kind.get("keeps", []):
            if keep == "mode":
                want = 0o640 if kind["setup"] == "file 640" else 0o600
                assert stat.S_IMODE(os.stat(target).st_mode) == want
            elif keep == "link":
                assert stat.S_ISLNK(st.st_mode)
            elif keep == "fifo":
                assert stat.S_ISFIFO(st.st_mode)
            elif keep == "device":
                assert stat.S_ISCHR(st.st_mode)
            else:
                raise AssertionError(f"unknown keep {keep}")
    assert not [p for p in os.listdir(tmp_path) if ".tmp-" in p]
