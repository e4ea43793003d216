"""The scaling curve: validation points read from evaluate's results, their mean and worst type, and the PNG."""

import math

import pytest

from esparkour.reports.scaling_curve import main, read_validations

HEADER = (
    "frames,held_out_variance,held_out_r2,held_out_gap_variance,held_out_gap_r2,held_out_flat_variance,"
    "held_out_flat_r2\n"
)


def _results(path, rates):
    lines = ["terrain,episodes,success_rate,success_rate_se"]
    for name, rate in rates.items():
        lines.append(f"{name},64,{rate},{math.sqrt(rate * (1 - rate) / 64)}")
    path.write_text("\n".join(lines) + "\n")
    return path


def test_points_give_their_mean_its_error_and_the_worst_type(tmp_path):
    _results(tmp_path / "a.csv", {"flat": 1.0, "gap": 0.75, "hurdle": 0.5})
    (tmp_path / "m.csv").write_text(f"series,frames,results\nrecipe,1000000,{tmp_path / 'a.csv'}\n")
    (point,) = read_validations(tmp_path / "m.csv")
    assert point.frames == 1000000 and point.worst == "hurdle"
    assert point.mean == pytest.approx(0.75)
    # sqrt(0 + 0.75*0.25/64 + 0.25/64) / 3
    assert point.mean_error == pytest.approx(math.sqrt((0.1875 + 0.25) / 64) / 3)


def test_the_command_writes_a_png_and_names_a_missing_results_file(tmp_path, capsys):
    pretrain = tmp_path / "pretrain.csv"
    pretrain.write_text(HEADER + "100000,0.03,0.3,0.06,0.2,1e-4,-9\n200000,0.03,0.4,0.06,0.3,1e-4,-8\n")
    _results(tmp_path / "a.csv", {"flat": 1.0, "gap": 0.5})
    _results(tmp_path / "b.csv", {"flat": 1.0, "gap": 0.75})
    manifest = tmp_path / "m.csv"
    manifest.write_text(f"series,frames,results\nr,100000,{tmp_path / 'a.csv'}\nr,200000,{tmp_path / 'b.csv'}\n")
    main([str(pretrain), str(manifest), "--out", str(tmp_path / "curve.png")])
    assert "r @ 200000 frames: flat 100.0 gap 75.0 (mean 87.5" in capsys.readouterr().out
    assert (tmp_path / "curve.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    manifest.write_text(f"series,frames,results\nr,100000,{tmp_path / 'none.csv'}\n")
    with pytest.raises(SystemExit, match="no results file .*none.csv"):
        main([str(pretrain), str(manifest), "--out", str(tmp_path / "curve.png")])
