"""The saturating law through a phase-0 curve: it recovers a known law and reads it at more frames."""

import json

import numpy as np
import pytest

from esparkour.reports.saturation import fit_saturating, main


def test_the_fit_recovers_a_known_law_and_its_value_at_more_frames():
    frames = np.arange(1, 15) * 100000.0
    fit = fit_saturating(frames, 0.6 - 0.1 * (frames / 1e6) ** -0.5)
    assert (fit.limit, fit.scale, fit.exponent) == pytest.approx((0.6, 0.1, 0.5), abs=0.003)
    assert fit.rms < 1e-4 and fit.points == 14
    assert fit.at(4e6) == pytest.approx(0.6 - 0.1 / 2, abs=0.002)


def test_too_few_points_are_refused():
    with pytest.raises(ValueError, match="at least 3 frame counts"):
        fit_saturating(np.array([1e5, 2e5, 2e5]), np.array([0.1, 0.2, np.nan]))


def test_the_command_reads_a_pretrain_csv_and_ends_with_json(tmp_path, capsys):
    path = tmp_path / "pretrain.csv"
    rows = [(f, 0.5 - 0.05 * (f / 1e6) ** -1.0) for f in (1e5, 2e5, 4e5, 8e5)]
    path.write_text("frames,held_out_r2\n" + "".join(f"{f:.0f},{v}\n" for f, v in rows))
    main([str(path), "--at", "1.6e6"])
    last = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert last["limit"] == pytest.approx(0.5, abs=0.002) and last["at"]["1600000"] == pytest.approx(
        0.5 - 0.05 / 1.6, abs=0.002
    )
