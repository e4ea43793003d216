"""Progress lines: one at each tenth of the work first reached, none repeated, the end left to the loop's own line."""

import pytest

from esparkour.recording.progress import Progress


def _lines(total: int, updates: list[int]) -> list[str]:
    lines: list[str] = []
    progress = Progress("[test] frames", total, lines.append)
    for done in updates:
        progress.update(done, "mse 0.5")
    return lines


def test_a_line_at_each_tenth_first_reached():
    lines = _lines(1000, list(range(0, 1001, 32)))
    assert [line.split()[2] for line in lines] == [
        "128/1000",
        "224/1000",
        "320/1000",
        "416/1000",
        "512/1000",
        "608/1000",
        "704/1000",
        "800/1000",
        "928/1000",
    ]
    assert lines[0].startswith("[test] frames 128/1000 (13 %)  mse 0.5  ") and lines[0].endswith(" s left")


def test_a_large_step_gives_one_line_and_the_end_none():
    assert [line.split()[2] for line in _lines(1000, [320, 320, 960, 1000])] == ["320/1000", "960/1000"]


def test_bad_totals_are_refused():
    with pytest.raises(ValueError, match="total >= 1"):
        Progress("[test]", 0)
