"""Reports a user reads: the per-row scandot diagnostics, the per-terrain scandot variance."""

import json

import numpy as np
import pytest
import torch

from esparkour.reports.scan_rows import row_errors, row_reliance


def test_scan_rows_find_the_row_a_policy_reads_and_score_estimates_per_row():
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(500, 53 + 12 * 11)).astype(np.float32)
    reads_row_2 = lambda o: o["policy"][:, 53 + 22:53 + 33].sum(1, keepdim=True) * torch.ones(1, 12)  # noqa: E731
    reliance = row_reliance(reads_row_2, obs, 12)
    assert reliance[2] > 1.0 and sum(reliance) == reliance[2], "only the row it reads moves its actions"
    truth = obs[:, 53:]
    estimate = truth.copy()
    estimate[:, 11:22] = 0.0  # row 1: a constant guess
    errors = row_errors(truth, estimate, 12)
    assert errors["mse"][0] == 0 and errors["correlation"][0] == pytest.approx(1.0)
    assert errors["mse"][1] == pytest.approx(errors["truth_variance"][1], rel=0.05), "a constant guess scores the variance"
    assert np.isnan(errors["correlation"][1]), "and has no correlation"



def test_the_raised_edge_profile_shows_a_bar_read_half_as_high_one_row_too_far():
    from esparkour.reports.scan_rows import raised_edge_profile

    rows, columns, frames = 12, 11, 40
    truth = np.full((frames, rows, columns), 0.0, np.float32)
    truth[:, 6] = -0.2  # a bar 0.2 m high at row 6: raised ground reads lower
    estimate = np.zeros_like(truth)
    estimate[:, 7] = -0.1
    profile = raised_edge_profile(truth.reshape(frames, -1), estimate.reshape(frames, -1), rows, reach=3)
    assert list(profile) == [6] and profile[6]["frames"] == frames, "every frame has its edge at row 6, none elsewhere"
    assert profile[6]["truth"] == pytest.approx([0, 0, 0, 0.2, 0, 0, 0])
    assert profile[6]["estimate"] == pytest.approx([0, 0, 0, 0, 0.1, 0, 0])
    near_edge = raised_edge_profile(truth.reshape(frames, -1)[:, :9 * columns], estimate.reshape(frames, -1)[:, :9 * columns], 9, reach=3)
    assert near_edge[6]["truth"][-1] is None, "rows beyond the scan have no height"


def test_the_pit_edge_profile_shows_a_gap_read_too_shallow_and_ignores_a_bar():
    from esparkour.reports.scan_rows import pit_edge_profile

    rows, columns, frames = 12, 11, 30
    truth = np.zeros((frames, rows, columns), np.float32)
    truth[:, 5:7] = 0.6  # a gap 0.6 m deep at rows 5-6: a pit reads higher
    truth[:, 9] = -0.2  # and a bar further on, which is no pit
    estimate = np.zeros_like(truth)
    estimate[:, 5:8] = 0.2
    profile = pit_edge_profile(truth.reshape(frames, -1), estimate.reshape(frames, -1), rows, reach=3)
    assert list(profile) == [5], "the gap's near edge, not the bar's"
    assert profile[5]["truth"] == pytest.approx([0, 0, 0, 0.6, 0.6, 0, 0])
    assert profile[5]["estimate"] == pytest.approx([0, 0, 0, 0.2, 0.2, 0.2, 0])


def test_the_confidence_rows_average_log_weights_where_they_were_stored_and_where_the_row_is_raised():
    from esparkour.policies.student import Student, StudentConfig
    from esparkour.reports.scan_rows import newest_confidence, row_confidence
    from esparkour.snn.neurons import NeuronConfig

    rows, columns, frames = 3, 2, 4
    truth = np.zeros((frames, rows, columns), np.float32)
    truth[:2, 2] = -0.2  # row 2 stands on a bar in the first two frames
    confidence = np.full((frames, rows, columns), np.nan, np.float32)  # row 0 never in view
    confidence[:, 1], confidence[:, 2] = 1.0, np.e
    confidence[:2, 2] = np.e ** 2  # the bar's views trusted more
    rowed = row_confidence(truth.reshape(frames, -1), confidence.reshape(frames, -1), rows)
    assert rowed["all"][0] is None and rowed["all"][1] == pytest.approx(0.0) and rowed["all"][2] == pytest.approx(1.5)
    assert rowed["raised"] == [None, None, pytest.approx(2.0)]
    cfg = StudentConfig(hidden=16, actor_hidden=[16], input="depth", spiking=False, latent_dim=3, scan_confidence=True)
    student = Student(cfg, NeuronConfig(), 1)
    student.set_scan_geometry(torch.tensor([[0.0, 0.0], [0.3, 0.0], [0.6, 0.0]]), torch.tensor([False, True, True]))
    state = student.initial_state(2)
    assert torch.isnan(newest_confidence(student, state)).all(), "no frame stored yet"
    with torch.no_grad():
        state = Student.reset_state(student.see(torch.rand(2, 58 * 87), torch.zeros(2, 53), torch.zeros(2, 1), state), torch.tensor([True, False]))
    newest = newest_confidence(student, state)
    assert torch.isnan(newest[0]).all() and torch.isnan(newest[1, 0]) and torch.equal(newest[1, 1:], torch.ones(2)), \
        "a new head weighs 1, out of view and after a reset nothing"


def test_the_answer_rows_count_bars_and_pits_found_and_answers_right_over_the_scandots_answered():
    from esparkour.reports.scan_rows import row_answers

    truth = np.array([[0.0, 0.0, -0.2, -0.2], [0.0, 0.0, -0.2, 0.5]])  # 2 rows of 2; row 1: 3 raised scandots, 1 pit
    answer = np.array([[np.nan, np.nan, 1, 0], [np.nan, np.nan, 1, 1]])  # row 0 out of view; 0 ground, 1 raised, 2 pit
    answers = row_answers(truth, answer, rows=2)
    # by hand, row 1: raised truths answered raised 2 of 3; raised answers with a raised truth 2 of 3
    assert set(answers) == {"raised"}, "without a pit depth the pit reads as ground"
    assert answers["raised"]["found"] == [None, pytest.approx(2 / 3)] and answers["raised"]["right"] == [None, pytest.approx(2 / 3)]
    answer[1, 3] = 2
    with_pits = row_answers(truth, answer, rows=2, pit_depth=0.08)
    assert with_pits["pit"]["found"] == [None, 1.0] and with_pits["pit"]["right"] == [None, 1.0]
    assert with_pits["raised"]["right"] == [None, 1.0], "the pit, answered a pit, is no wrong raised answer"


def test_the_answer_values_average_each_answers_value_and_the_plain_estimate_over_its_truths_in_view():
    from esparkour.reports.scan_rows import answer_values

    truth = np.array([[0.6, 0.0, -0.2, 0.6]])  # a pit, flat ground, a bar, and a pit out of view
    values = np.array([[[0.0, -0.1, 0.5], [0.0, -0.1, 0.3], [0.0, -0.15, 0.2], [0.0, 0.0, 9.0]]])  # [ground, raised, pit]
    plain = np.array([[0.3, 0.0, -0.05, 9.0]])
    got = answer_values(truth, values, plain, np.array([True, True, True, False]), pit_depth=0.08)
    assert got["pit"] == {"cases": 1, "truth": pytest.approx(0.6), "value": pytest.approx(0.5), "plain": pytest.approx(0.3)}
    assert got["raised"] == {"cases": 1, "truth": pytest.approx(-0.2), "value": pytest.approx(-0.15), "plain": pytest.approx(-0.05)}
    assert set(answer_values(truth, values[..., :2], plain, np.ones(4, bool))) == {"raised"}


def test_the_state_probe_recovers_an_offset_a_state_encodes_and_scores_noise_as_unknown():
    from esparkour.reports.state_probe import ridge_probe

    rng = np.random.default_rng(0)
    offset = rng.uniform(-5, 5, 2000)
    state = rng.normal(size=(2000, 64))
    state[:, 3] = offset + 0.1 * state[:, 3]  # one unit of the state carries the offset
    known = ridge_probe(state[:1500], offset[:1500], state[1500:], offset[1500:])
    assert known["r2"] > 0.95 and known["rmse"] < 0.2 * known["sd"]
    unknown = ridge_probe(state[:1500, 4:], offset[:1500], state[1500:, 4:], offset[1500:])
    assert unknown["r2"] < 0.05, "a state without the offset cannot be probed for it"

def test_training_success_curves_are_rolling_means_that_skip_iterations_without_episodes():
    import math

    from esparkour.reports.curves import _rolling_mean

    nan = float("nan")
    smoothed = _rolling_mean([1.0, nan, 0.0, 1.0, nan, nan], 2)
    assert smoothed[:5] == [1.0, 1.0, 0.0, 0.5, 1.0] and math.isnan(smoothed[5]), "no episode ended in the whole window: no value"


def test_type_variance_reports_that_flat_ground_barely_varies_and_weighs_at_the_cap(tmp_path):
    from esparkour.reports.type_variance import main

    result = main(["--steps", "150", "--robots", "16", "--out", str(tmp_path), "terrain.types=[flat,gap,hurdle]"])
    assert json.loads((tmp_path / "type_variance.json").read_text()) == result
    assert "| flat |" in (tmp_path / "type_variance.md").read_text()
    flat, gap = result["types"]["flat"], result["types"]["gap"]
    shares = [row["share"] for row in result["types"].values()]
    assert sum(shares) == pytest.approx(1.0) and min(shares) > 0.2
    assert gap["variance_in_view"] > 10 * flat["variance_in_view"], "150 steps in, the pits are in view"
    assert flat["weight_all"] == flat["weight_in_view"] == 10.0 and gap["weight_all"] < 1.0 and gap["weight_in_view"] < 1.0
    hurdle = result["types"]["hurdle"]
    assert max(flat["raised_in_view"], gap["raised_in_view"]) < 0.01 < hurdle["raised_in_view"], "only the bars stand up"
    assert hurdle["raised_in_view"] < hurdle["raised_weight_share"] < 5 * hurdle["raised_in_view"], "weight 5, normalised"


def test_scan_errors_fits_a_model_the_env_can_load_from_a_students_rollout(tmp_path):
    from esparkour.envs.scan_error_model import ScanErrorModel
    from esparkour.reports.scan_errors import main

    result = main(["--levels", "3", "--steps", "4", "--robots", "4", "--out", str(tmp_path)])
    model = ScanErrorModel.load(tmp_path / "scan_error_model.npz")
    assert model.types == ("flat", "gap", "hurdle", "parkour", "step") and model.source.endswith("model.pt")
    assert set(result["types"]) == set(model.types) and (tmp_path / "scan_errors.md").is_file()
    assert all(s["samples"] == 4 * 4 and s["estimate_mse"] > 0 for s in result["types"].values())


def test_a_sweeps_plot_labels_its_bars_by_the_swept_values_alone():
    from esparkour.reports.sweep import swept_labels

    jobs = ["evaluate.policy=student terrain=hurdle sensors.camera.pitch_deg=20",
            "evaluate.policy=student terrain=hurdle sensors.camera.pitch_deg=25"]
    assert swept_labels(jobs) == ["sensors.camera.pitch_deg=20", "sensors.camera.pitch_deg=25"]
    assert swept_labels(["neuron=if timestep=4", "neuron=lif timestep=8"]) == ["neuron=if timestep=4", "neuron=lif timestep=8"]
    assert swept_labels(jobs[:1]) == jobs[:1], "a lone job keeps its overrides"


def test_crossings_keep_each_passages_least_clearance_and_place_a_failure_against_the_bars_front_edge():
    from esparkour.reports.crossings import PassageLog, nearest_front_edge, summarise

    log = PassageLog(robots=2, feet=1)
    for over, clearance in (([True, False], [0.10, 0.0]), ([True, True], [0.05, 0.3]), ([True, True], [0.20, 0.1]),
                            ([False, True], [0.0, 0.0])):
        log.update(np.array(over)[:, None], np.array(clearance)[:, None])
    assert log.closed == [[0.05]], "robot 0's passage ended at its least clearance; robot 1's is still open"
    log.drop(np.array([1]))
    log.update(np.array([[False], [False]]), np.zeros((2, 1)))
    assert log.closed == [[0.05]], "a passage cut by a reset is no passage"

    class Bar:  # a bar 0.2 m high from x = 1.0 to 1.2 m
        def height(self, xy):
            return np.where((xy[:, 0] >= 1.0) & (xy[:, 0] < 1.2), 0.2, 0.0)

    edge = nearest_front_edge(Bar(), np.array([[0.9, 0.0], [1.3, 0.0], [5.0, 0.0]]), np.zeros(3))
    assert edge[:2] == pytest.approx([-0.1, 0.3], abs=0.011) and np.isnan(edge[2])
    summary = summarise([[0.1, -0.05, 0.0, 0.2]], {"fall": [0.1, 0.3, float("nan")]}, {"success": 1, "fall": 3, "time_out": 0})
    assert summary["feet"]["FL"]["share_below_0.02"] == 0.5
    assert summary["failures_by_base_x_less_edge_m"]["fall"] == {"-inf..-0.20": 0, "-0.20..+0.00": 0, "+0.00..+0.20": 1,
                                                                  "+0.20..+0.45": 1, "+0.45..+inf": 0, "none within 1.5 m": 1}


def test_a_rates_binomial_standard_error_is_checked_by_hand():
    from esparkour.reports.metrics import binomial_standard_error

    assert binomial_standard_error(0.5, 4) == pytest.approx(0.25)  # sqrt(0.5 * 0.5 / 4)
    assert binomial_standard_error(0.75, 48) == pytest.approx(0.0625)  # sqrt(0.1875 / 48) = sqrt(1 / 256)
    assert binomial_standard_error(1.0, 32) == 0.0
    with pytest.raises(ValueError, match="0 episodes"):
        binomial_standard_error(0.5, 0)


RESULTS = {"policy": "teacher", "level": 3, "terrain_seed": 1000, "layouts": 1, "speed": 1.0, "lighting": "normal",
           "terrains": {"flat": {"episodes": 4, "success_rate": 0.5, "success_rate_se": 0.25},
                        "gap": {"episodes": 4, "success_rate": 1.0, "success_rate_se": 0.0}}}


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
    reference.write_text(json.dumps({**RESULTS, "terrains": {"flat": {"success_rate": 1.0},
                                                             "gap": {"success_rate": 0.8}}}))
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
