"""Outputs the stages write: training curves, result tables with their standard errors, a sweep's report, the job
log."""

import json

import pytest


def test_training_success_curves_are_rolling_means_that_skip_iterations_without_episodes():
    import math

    from esparkour.reports.curves import _rolling_mean

    nan = float("nan")
    smoothed = _rolling_mean([1.0, nan, 0.0, 1.0, nan, nan], 2)
    assert smoothed[:5] == [1.0, 1.0, 0.0, 0.5, 1.0] and math.isnan(smoothed[5]), (
        "no episode ended in the whole window: no value"
    )


def test_a_sweeps_plot_labels_its_bars_by_the_swept_values_alone():
    from esparkour.reports.sweep import swept_labels

    jobs = [
        "evaluate.policy=student terrain=hurdle sensors.camera.pitch_deg=20",
        "evaluate.policy=student terrain=hurdle sensors.camera.pitch_deg=25",
    ]
    assert swept_labels(jobs) == ["sensors.camera.pitch_deg=20", "sensors.camera.pitch_deg=25"]
    assert swept_labels(["neuron=if timestep=4", "neuron=lif timestep=8"]) == [
        "neuron=if timestep=4",
        "neuron=lif timestep=8",
    ]
    assert swept_labels(jobs[:1]) == jobs[:1], "a lone job keeps its overrides"


def test_a_rates_binomial_standard_error_is_checked_by_hand():
    from esparkour.reports.metrics import binomial_standard_error

    assert binomial_standard_error(0.5, 4) == pytest.approx(0.25)  # sqrt(0.5 * 0.5 / 4)
    assert binomial_standard_error(0.75, 48) == pytest.approx(0.0625)  # sqrt(0.1875 / 48) = sqrt(1 / 256)
    assert binomial_standard_error(1.0, 32) == 0.0
    with pytest.raises(ValueError, match="0 episodes"):
        binomial_standard_error(0.5, 0)


RESULTS = {
    "policy": "teacher",
    "level": 3,
    "terrain_seed": 1000,
    "layouts": 1,
    "speed": 1.0,
    "lighting": "normal",
    "terrains": {
        "flat": {"episodes": 4, "success_rate": 0.5, "success_rate_se": 0.25},
        "gap": {"episodes": 4, "success_rate": 1.0, "success_rate_se": 0.0},
    },
}


def test_results_files_carry_the_standard_error(tmp_path):
    import csv

    from esparkour.reports.tables import write_results

    write_results(tmp_path, RESULTS)
    assert json.loads((tmp_path / "results.json").read_text())["terrains"]["flat"]["success_rate_se"] == 0.25
    rows = list(csv.DictReader((tmp_path / "results.csv").open()))
    assert [r["success_rate_se"] for r in rows] == ["0.25", "0.0"]
    md = (tmp_path / "results.md").read_text().splitlines()
    assert md[2] == "| terrain | episodes | success_rate | success_rate_se |"
    assert md[4] == "| flat | 4 | 0.500 | 0.250 |"


def test_report_on_a_single_run_prints_its_table_and_its_shares(tmp_path, capsys):
    from esparkour.reports.sweep import report

    (tmp_path / "results.json").write_text(json.dumps(RESULTS))
    reference = tmp_path / "reference.json"
    reference.write_text(
        json.dumps({**RESULTS, "terrains": {"flat": {"success_rate": 1.0}, "gap": {"success_rate": 0.8}}})
    )
    assert report([str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "| flat | 4 | 0.500 | 0.250 |" in out and "no job directories" not in out
    assert report([str(tmp_path), "--against", str(reference)]) == 0
    assert "share_flat: 0.500, share_gap: 1.250, worst_share: 0.500" in capsys.readouterr().out
    assert not (tmp_path / "sweep.md").exists(), "a single run is read, not written to"


def test_report_on_a_folder_with_neither_jobs_nor_results_says_so(tmp_path, capsys):
    from esparkour.reports.sweep import report

    assert report([str(tmp_path)]) == 2
    assert "no job directories" in capsys.readouterr().err


def test_a_stage_line_goes_to_the_console_once_and_to_the_jobs_log_file(tmp_path, capsys):
    import logging

    from esparkour.stages.common import log_line

    handler = logging.FileHandler(tmp_path / "cli.log")  # what Hydra's job logging puts on the root logger
    logging.getLogger().addHandler(handler)
    try:
        log_line("[evaluate] results: here")
    finally:
        logging.getLogger().removeHandler(handler)
        handler.close()
    assert capsys.readouterr().out == "[evaluate] results: here\n"
    assert (tmp_path / "cli.log").read_text() == "[evaluate] results: here\n"
