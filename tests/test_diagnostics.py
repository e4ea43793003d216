"""The research probes (``python -m esparkour.diagnostics.NAME``): their measures by hand, and their shared command
line."""

import numpy as np
import pytest
import torch

from esparkour.diagnostics.crossings import PassageLog, nearest_front_edge, summarise
from esparkour.diagnostics.encoder_probe import linear_probe
from esparkour.diagnostics.probe import markdown_table, write_report
from esparkour.diagnostics.scan_errors import main as scan_errors
from esparkour.diagnostics.scan_rows import (
    answer_values,
    pit_edge_profile,
    raised_edge_profile,
    row_answers,
    row_errors,
    row_reliance,
)
from esparkour.diagnostics.state_probe import ridge_probe
from esparkour.envs.scan_error_model import ScanErrorModel


def test_a_probes_table_and_files_hold_what_it_printed(tmp_path, capsys):
    lines = ["# A probe", "", *markdown_table(["row", "value"], [[0, "0.5"], [1, ""]])]
    assert lines[2:] == ["| row | value |", "|---|---|", "| 0 | 0.5 |", "| 1 |  |"]
    result = write_report(tmp_path / "out", "probe", lines, {"rows": 2})
    printed = capsys.readouterr().out.splitlines()
    assert printed[-1] == '{"rows": 2}' and printed[:-1] == lines, "the tables, then the JSON as the last line"
    assert (tmp_path / "out" / "probe.md").read_text() == "\n".join(lines) + "\n" and result == {"rows": 2}


def test_every_probe_runs_as_a_module_and_answers_help_with_its_docstring():
    import pkgutil
    import subprocess
    import sys

    import esparkour.diagnostics

    probes = sorted(m.name for m in pkgutil.iter_modules(esparkour.diagnostics.__path__) if m.name != "probe")
    assert len(probes) >= 6
    script = (
        "import runpy, sys\n"
        f"for name in {probes!r}:\n"
        "    sys.argv = [name, '--help']\n"
        "    try:\n"
        "        runpy.run_module(f'esparkour.diagnostics.{name}', run_name='__main__')\n"
        "    except SystemExit as done:\n"
        "        assert done.code == 0, name\n"
    )
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    for name in probes:
        assert f"python -m esparkour.diagnostics.{name}" in out.stdout and "--threads" in out.stdout


def test_scan_rows_find_the_row_a_policy_reads_and_score_estimates_per_row():
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(500, 53 + 12 * 11)).astype(np.float32)
    reads_row_2 = lambda o: o["policy"][:, 53 + 22 : 53 + 33].sum(1, keepdim=True) * torch.ones(1, 12)  # noqa: E731
    reliance = row_reliance(reads_row_2, obs, 12)
    assert reliance[2] > 1.0 and sum(reliance) == reliance[2], "only the row it reads moves its actions"
    truth = obs[:, 53:]
    estimate = truth.copy()
    estimate[:, 11:22] = 0.0  # row 1: a constant guess
    errors = row_errors(truth, estimate, 12)
    assert errors["mse"][0] == 0 and errors["correlation"][0] == pytest.approx(1.0)
    assert errors["mse"][1] == pytest.approx(errors["truth_variance"][1], rel=0.05), (
        "a constant guess scores the variance"
    )
    assert np.isnan(errors["correlation"][1]), "and has no correlation"


def test_the_raised_edge_profile_shows_a_bar_read_half_as_high_one_row_too_far():
    rows, columns, frames = 12, 11, 40
    truth = np.full((frames, rows, columns), 0.0, np.float32)
    truth[:, 6] = -0.2  # a bar 0.2 m high at row 6: raised ground reads lower
    estimate = np.zeros_like(truth)
    estimate[:, 7] = -0.1
    profile = raised_edge_profile(truth.reshape(frames, -1), estimate.reshape(frames, -1), rows, reach=3)
    assert list(profile) == [6] and profile[6]["frames"] == frames, "every frame has its edge at row 6, none elsewhere"
    assert profile[6]["truth"] == pytest.approx([0, 0, 0, 0.2, 0, 0, 0])
    assert profile[6]["estimate"] == pytest.approx([0, 0, 0, 0, 0.1, 0, 0])
    near_edge = raised_edge_profile(
        truth.reshape(frames, -1)[:, : 9 * columns], estimate.reshape(frames, -1)[:, : 9 * columns], 9, reach=3
    )
    assert near_edge[6]["truth"][-1] is None, "rows beyond the scan have no height"


def test_the_pit_edge_profile_shows_a_gap_read_too_shallow_and_ignores_a_bar():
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


def test_the_answer_rows_count_bars_found_and_answers_right_over_the_scandots_answered():
    truth = np.array([[0.0, 0.0, -0.2, -0.2], [0.0, 0.0, -0.2, 0.5]])  # 2 rows of 2; row 1: 3 raised scandots, 1 pit
    answer = np.array([[np.nan, np.nan, 1, 0], [np.nan, np.nan, 1, 1]])  # row 0 out of view; 0 ground, 1 raised
    answers = row_answers(truth, answer, rows=2)
    # by hand, row 1: raised truths answered raised 2 of 3; raised answers with a raised truth 2 of 3 (the pit is
    # ground)
    assert set(answers) == {"raised"}
    assert answers["raised"]["found"] == [None, pytest.approx(2 / 3)] and answers["raised"]["right"] == [
        None,
        pytest.approx(2 / 3),
    ]


def test_the_answer_values_average_the_raised_value_and_plain_estimate_over_bars_in_view():
    truth = np.array([[0.6, 0.0, -0.2, -0.2]])  # a pit, flat ground, a bar, and a bar out of view
    values = np.array([[[0.0, -0.1], [0.0, -0.1], [0.0, -0.15], [0.0, 9.0]]])  # [ground, raised]
    plain = np.array([[0.3, 0.0, -0.05, 9.0]])
    got = answer_values(truth, values, plain, np.array([True, True, True, False]))
    assert got == {
        "raised": {
            "cases": 1,
            "truth": pytest.approx(-0.2),
            "value": pytest.approx(-0.15),
            "plain": pytest.approx(-0.05),
        }
    }


def test_the_state_probe_recovers_an_offset_a_state_encodes_and_scores_noise_as_unknown():
    rng = np.random.default_rng(0)
    offset = rng.uniform(-5, 5, 2000)
    state = rng.normal(size=(2000, 64))
    state[:, 3] = offset + 0.1 * state[:, 3]  # one unit of the state carries the offset
    known = ridge_probe(state[:1500], offset[:1500], state[1500:], offset[1500:])
    assert known["r2"] > 0.95 and known["rmse"] < 0.2 * known["sd"]
    unknown = ridge_probe(state[:1500, 4:], offset[:1500], state[1500:, 4:], offset[1500:])
    assert unknown["r2"] < 0.05, "a state without the offset cannot be probed for it"


def test_scan_errors_writes_the_files_the_shipped_fitted_teacher_was_trained_on(tmp_path):
    """models/teacher_fitted_errors was trained on this probe's files: a new run writes the same fields, and the
    shipped model still loads."""
    import json
    from pathlib import Path

    result = scan_errors(["--levels", "3", "--steps", "4", "--robots", "4", "--out", str(tmp_path)])
    model = ScanErrorModel.load(tmp_path / "scan_error_model.npz")
    assert model.types == ("flat", "gap", "hurdle", "parkour", "step") and model.source.endswith("model.pt")
    assert set(result["types"]) == set(model.types) and (tmp_path / "scan_errors.md").is_file()
    assert all(s["samples"] == 4 * 4 and s["estimate_mse"] > 0 for s in result["types"].values())
    shipped = Path(__file__).resolve().parents[1] / "models" / "teacher_fitted_errors"
    report = json.loads((shipped / "scan_errors.json").read_text())
    assert set(report) == set(result) and set(next(iter(report["types"].values()))) == set(result["types"]["flat"])
    assert set(ScanErrorModel.load(shipped / "scan_error_model.npz").types) == set(report["types"])


def test_crossings_keep_a_passages_least_clearance_and_place_a_failure_against_the_bar():
    log = PassageLog(robots=2, feet=1)
    for over, clearance in (
        ([True, False], [0.10, 0.0]),
        ([True, True], [0.05, 0.3]),
        ([True, True], [0.20, 0.1]),
        ([False, True], [0.0, 0.0]),
    ):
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
    summary = summarise(
        [[0.1, -0.05, 0.0, 0.2]], {"fall": [0.1, 0.3, float("nan")]}, {"success": 1, "fall": 3, "time_out": 0}
    )
    assert summary["feet"]["FL"]["share_below_0.02"] == 0.5
    assert summary["failures_by_base_x_less_edge_m"]["fall"] == {
        "-inf..-0.20": 0,
        "-0.20..+0.00": 0,
        "+0.00..+0.20": 1,
        "+0.20..+0.45": 1,
        "+0.45..+inf": 0,
        "none within 1.5 m": 1,
    }


def test_the_encoder_probe_recovers_a_linear_map_with_a_bias_per_scandot():
    generator = torch.Generator().manual_seed(0)
    features = 10.0 * torch.randn(2000, 6, generator=generator) + 3.0  # scaled and shifted: the ridge is relative
    weight, bias = torch.randn(4, 6, generator=generator), torch.tensor([0.5, -1.0, 2.0, 0.0])
    probe = linear_probe(features, features @ weight.T + bias, ridge=1e-9)
    assert torch.allclose(probe.weight, weight, atol=1e-4) and torch.allclose(probe.bias, bias, atol=1e-3)
    shrunk = linear_probe(features, features @ weight.T + bias, ridge=1.0)
    assert shrunk.weight.norm() < 0.6 * weight.norm(), "a ridge as large as the features' variance halves the map"
    assert torch.allclose(shrunk(features).mean(0), bias + features.mean(0) @ weight.T, atol=1e-3), (
        "the bias keeps each scandot's mean whatever the ridge"
    )
