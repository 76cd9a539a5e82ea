"""Results folders (warpgecko.io.outputs): written whole or not at all; a second run into the same
folder replaces all of it, never mixes; a folder that is not a warpgecko result is never touched."""
import os
import stat

import pytest

from warpgecko.io.outputs import MANIFEST, check_out_dir, staged_output


def test_a_second_run_replaces_the_first_whole(tmp_path):
    out = tmp_path / "runs" / "seta"
    with staged_output(out, "first") as tmp:
        (tmp / "seta_pulloff.json").write_text("1")
        (tmp / "seta.rrd").write_text("old replay")
        (tmp / "spatula").mkdir()
        (tmp / "spatula" / "spatula_pulloff.json").write_text("1")
    assert (out / MANIFEST).is_file() and (out / "seta.rrd").is_file()
    mode = stat.S_IMODE(os.stat(out).st_mode)
    assert mode & 0o755 == 0o755 & ~_umask()  # the results folder is not private like a temp folder
    with staged_output(out, "second") as tmp:
        (tmp / "seta_pulloff.json").write_text("2")
    assert sorted(p.name for p in out.iterdir()) == sorted([MANIFEST, "seta_pulloff.json"])  # no stale replay
    assert (out / "seta_pulloff.json").read_text() == "2" and "second" in (out / MANIFEST).read_text()
    assert sorted(p.name for p in out.parent.iterdir()) == ["seta"]  # no staging or replaced folder left


def test_a_failed_run_keeps_the_earlier_results_and_leaves_nothing(tmp_path):
    out = tmp_path / "out"
    with staged_output(out) as tmp:
        (tmp / "a.json").write_text("good")
    with pytest.raises(RuntimeError):
        with staged_output(out) as tmp:
            (tmp / "a.json").write_text("half")
            raise RuntimeError("the solver gave up")
    assert (out / "a.json").read_text() == "good"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    with pytest.raises(KeyboardInterrupt):
        with staged_output(tmp_path / "new" / "deeper") as tmp:
            (tmp / "x").write_text("x")
            raise KeyboardInterrupt
    assert not (tmp_path / "new").exists()  # the folders this run created went with it


def test_files_named_by_their_own_path_commit_with_the_folder(tmp_path):
    out = tmp_path / "out"
    inside, outside = out / "replay" / "r.rrd", tmp_path / "elsewhere" / "r.rrd"
    with staged_output(out) as tmp:
        tmp.file(inside).write_text("in")
        staged = tmp.file(outside)
        staged.write_text("out")
        assert not outside.exists()  # only on success
    assert inside.read_text() == "in" and outside.read_text() == "out"
    assert sorted(p.name for p in outside.parent.iterdir()) == ["r.rrd"]
    with pytest.raises(RuntimeError):
        with staged_output(out) as tmp:
            tmp.file(outside).write_text("half")
            raise RuntimeError
    assert outside.read_text() == "out" and sorted(p.name for p in outside.parent.iterdir()) == ["r.rrd"]


def test_what_cannot_take_results_is_refused_by_name(tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(ValueError, match="--out .* is a file"):
        check_out_dir(tmp_path / "file", "--out")
    with pytest.raises(ValueError, match="--out .* is a file"):
        check_out_dir(tmp_path / "file" / "below", "--out")
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "thesis.tex").write_text("x")
    with pytest.raises(ValueError, match="holds no warpgecko results"):
        check_out_dir(tmp_path / "mine", "--out")
    with pytest.raises(ValueError, match="holds no warpgecko results"):
        with staged_output(tmp_path / "mine"):
            pass
    assert (tmp_path / "mine" / "thesis.tex").is_file()
    (tmp_path / "empty").mkdir()
    check_out_dir(tmp_path / "empty")  # an empty folder is fine
    check_out_dir(tmp_path / "not" / "yet")  # so is a new one
    if os.geteuid() != 0:  # root writes anywhere
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o500)
        with pytest.raises(ValueError, match="not writable"):
            check_out_dir(ro / "new", "--out")


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def test_a_signal_that_lands_in_a_finalizer_is_sent_again_instead_of_lost(monkeypatch):
    """Python loses an exception raised while a ``__del__`` runs ("Exception ignored"), and a
    SIGTERM that landed in a Warp array's finalizer let a run go on to its end: the handler sends
    the signal again instead, and raises where no finalizer runs."""
    import signal
    import sys
    import threading

    from warpgecko.io import outputs

    sent = []
    monkeypatch.setattr(outputs.os, "kill", lambda pid, sig: sent.append((pid, sig)))
    raised = []

    class Dropped:
        def __del__(self):
            try:
                outputs.raise_outside_finalizers(signal.SIGTERM, sys._getframe(), SystemExit(143))
            except SystemExit:
                raised.append(True)

    Dropped()  # dropped at once: its __del__ runs the handler
    deadline = threading.Event()
    for _ in range(100):
        if sent:
            break
        deadline.wait(outputs.RESEND_S)
    assert not raised and sent == [(os.getpid(), signal.SIGTERM)]
    with pytest.raises(SystemExit):
        outputs.raise_outside_finalizers(signal.SIGTERM, sys._getframe(), SystemExit(143))
