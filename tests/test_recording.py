"""Recordings to Rerun .rrd files (warpgecko.io.recording); skipped pieces need rerun-sdk."""
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from warpgecko.io import recording


def _spatula(n=10):
    s = np.linspace(0.0, 200.0, n)
    return np.stack([s, np.zeros(n), 0.3 + 0.001 * s**1.5], axis=1)


def _seta(n_branch=8, m=4):
    strips = [np.stack([np.full(m, 10.0 * i), np.zeros(m), np.linspace(50.0, 0.5, m)], axis=1)
              for i in range(n_branch)]
    tips = np.array([s[-1] for s in strips])
    return strips, tips


def test_write_and_read_back(tmp_path):
    pytest.importorskip("rerun")
    path = tmp_path / "sub" / "run.rrd"
    with recording.Recorder(path, application_id="warpgecko-test", u_timeline=recording.U_SETA,
                            blueprint=recording.seta_blueprint) as rec:
        rec.substrate((-50.0, 250.0), (-50.0, 50.0))
        rec.series("curve/P_uN/cascade", "cascade", (255, 0, 0), points=True)
        for k in range(5):
            c = _spatula()
            c[:, 2] += k
            tr = np.linspace(-0.5, 0.2, len(c) - 1) * (k + 1) / 5
            recording.log_spatula_step(rec, k, u_nm=float(k), P_nN=-0.1 * k, branch="A-C", centreline=c,
                                       segment_traction=tr, traction_range=(-0.5, 0.2))
        strips, tips = _seta()
        for j in range(3):
            released = np.arange(8) < 2 * j            # step 0: none released (empty strips)
            recording.log_seta_step(rec, 10 + j, u_nm=5.0 + j, P_nN=1000.0 - j, n_attached=int((~released).sum()),
                                    equilibrium=j != 1, branch_strips=strips, branch_released=released, tips=tips,
                                    tip_attached=~released, radius=0.5, tip_radius=1.0)
        rec.points("extra/one_point", [0.0, 0.0, 0.0], (255, 255, 0))
    assert path.is_file()

    info = recording.read_recording(path)
    assert info["application_id"] == "warpgecko-test"
    for e in ["substrate", "spatula/centreline", "curve/A-C", "curve/P_uN/equilibrium", "curve/P_uN/cascade",
              "tips/attached", "seta/attached", "seta/released", "seta/tips", "extra/one_point"]:
        assert e in info["entities"], (e, info["entities"])
    assert info["entities"] == sorted(info["entities"])
    assert info["static_entities"] == ["curve/P_uN/cascade", "substrate"]  # the series style is static
    spe = info["steps_per_entity"]
    assert spe["spatula/centreline"] == spe["curve/A-C"] == 5
    for e in ["seta/attached", "seta/released", "seta/tips", "tips/attached"]:
        assert spe[e] == 3, (e, spe[e])
    assert spe["curve/P_uN/equilibrium"] == 2 and spe["curve/P_uN/cascade"] == 1
    assert info["steps"] == [0, 1, 2, 3, 4, 10, 11, 12]
    assert info["n_steps"] == 8
    assert "substrate" not in spe
    assert info["timelines"] == ["load_step", "u_nm"]
    # the curve against u: x is the displacement (nm), y the force in uN
    u, P = recording.read_series(path, "curve/P_uN/equilibrium", "u_nm")
    assert u.tolist() == [5, 7] and P == pytest.approx([1.0, 0.998])
    bp = info["blueprint"]
    assert bp["timeline"] == "u_nm"
    kinds = sorted(v[0] for v in bp["views"])
    assert kinds == ["3D", "TimeSeries", "TimeSeries"]
    assert {v[2] for v in bp["views"]} == {"/", "/curve", "/tips"}


def test_spatula_replay_has_its_blueprint_and_a_u_timeline_in_pm(tmp_path):
    pytest.importorskip("rerun")
    path = tmp_path / "s.rrd"
    with recording.Recorder(path, u_timeline=recording.U_SPATULA, blueprint=recording.spatula_blueprint) as rec:
        for k, (u, P, b) in enumerate([(0.0, 0.0, "B-A"), (-2.0, -0.4, "B-A"), (184.53125, 5.9, "A-C")]):
            recording.log_spatula_step(rec, k, u, P, b, _spatula(), np.zeros(9))
    info = recording.read_recording(path)
    assert info["timelines"] == ["load_step", "u_pm"] and info["blueprint"]["timeline"] == "u_pm"
    assert sorted(v[0] for v in info["blueprint"]["views"]) == ["3D", "TimeSeries"]
    u, P = recording.read_series(path, "curve/B-A", "u_pm")
    assert u.tolist() == [-2000, 0] and P.tolist() == [-0.4, 0.0]
    assert recording.read_series(path, "curve/A-C", "u_pm")[0].tolist() == [184531]


def test_two_recordings_coexist(tmp_path):
    pytest.importorskip("rerun")
    a = recording.Recorder(tmp_path / "a.rrd")
    b = recording.Recorder(tmp_path / "b.rrd")
    for k in range(4):
        a.step(k)
        a.scalar("curve/u_nm", k)
        if k < 2:
            b.step(k)
            b.scalar("curve/P_nN", -k)
    a.close()
    a.close()                                            # idempotent
    b.close()
    ia, ib = recording.read_recording(tmp_path / "a.rrd"), recording.read_recording(tmp_path / "b.rrd")
    assert ia["entities"] == ["curve/u_nm"] and ia["n_steps"] == 4 and ia["blueprint"] is None
    assert ib["entities"] == ["curve/P_nN"] and ib["n_steps"] == 2
    with pytest.raises(RuntimeError, match="closed"):
        a.step(5)


def test_polyline_plain_and_bad_values(tmp_path):
    pytest.importorskip("rerun")
    with recording.Recorder(tmp_path / "p.rrd") as rec:
        rec.step(0)
        rec.polyline("line", _spatula(), radius=0.2)
        with pytest.raises(ValueError, match="n-1"):
            rec.polyline("line", _spatula(), values=np.zeros(10))
    assert recording.read_recording(tmp_path / "p.rrd")["steps_per_entity"] == {"line": 1}


def test_diverging_colors():
    c = recording.diverging_colors([-2.0, -1.0, 0.0, 0.5, 1.0, 5.0, np.nan], (-1.0, 0.5))
    assert c.shape == (7, 3) and c.dtype == np.uint8
    blue, grey, red = c[1], c[2], c[4]
    assert blue[2] > blue[0] and red[0] > red[2]          # negative blue, positive red
    assert np.array_equal(c[0], blue) and np.array_equal(c[3], red) and np.array_equal(c[5], red)  # clipped
    assert grey[0] == grey[1] == grey[2] and np.array_equal(c[6], grey)  # 0 and NaN neutral
    sym = recording.diverging_colors([-3.0, 3.0])           # default symmetric range
    assert np.array_equal(sym[0], blue) and np.array_equal(sym[1], red)


def test_without_rerun_import_ok_and_clear_error(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "rerun", None)        # `import rerun` now raises ImportError
    with pytest.raises(RuntimeError, match=r"pip install rerun-sdk==0\.41\.\*") as err:
        recording.Recorder(tmp_path / "x.rrd")
    assert "optional" in str(err.value)
    with pytest.raises(RuntimeError, match="rerun-sdk"):
        recording.read_recording(tmp_path / "x.rrd")
    assert not (tmp_path / "x.rrd").exists()


def test_module_import_does_not_import_rerun(tmp_path):
    """In a fresh interpreter with a `rerun` that fails to import, the module still imports."""
    fake = tmp_path / "fake"
    fake.mkdir()
    (fake / "rerun.py").write_text("raise ImportError('fake: no rerun here')\n")
    code = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(fake)!r})
        import warpgecko.io.recording as r
        assert 'rerun' not in sys.modules, 'warpgecko.io.recording imported rerun eagerly'
        try:
            r.Recorder({str(tmp_path / 'y.rrd')!r})
        except RuntimeError as e:
            assert 'pip install rerun-sdk==0.41.*' in str(e), e
            print('OK')
        else:
            raise SystemExit('no RuntimeError')
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().endswith("OK")
