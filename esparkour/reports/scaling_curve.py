"""The campaign's scaling curve: phase 0's held-out fit and the validation terrain's success against phase-0 frames.

Issue #43 asks for both against frames in the model's README. The fit comes from the run's ``pretrain.csv`` (one row
per ``distill.pretrain_report_every`` frames); the success from the ``results.csv`` of ``esparkour evaluate`` on the
validation terrain, one per DAgger from a milestone, listed in a manifest with columns ``series`` (the DAgger recipe
the points share: only points of one series are comparable), ``frames`` (the milestone's phase-0 frames) and
``results`` (the path of its results.csv, relative to the working directory):

    python -m esparkour.reports.scaling_curve campaigns/event_snn/pretrain.csv campaigns/event_snn/validations.csv \
        --out models/student/event_snn/scaling_curve.png

prints one line per validation point and writes the PNG: R^2 overall and per type on the left; on the right, per
series, the mean success over the terrain types (solid) and its worst type's (dashed), each with its standard error.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path

from esparkour.reports.curves import draw_phase_0_fit, plt
from esparkour.reports.metrics import read_rows


@dataclass(frozen=True)
class ValidationPoint:
    series: str
    frames: int
    rates: dict[str, float]  # success rate per terrain type
    errors: dict[str, float]  # its standard error

    @property
    def mean(self) -> float:
        return sum(self.rates.values()) / len(self.rates)

    @property
    def mean_error(self) -> float:
        """The standard error of the mean of independent per-type rates."""
        return math.sqrt(sum(e * e for e in self.errors.values())) / len(self.errors)

    @property
    def worst(self) -> str:
        return min(self.rates, key=self.rates.__getitem__)


def read_validations(manifest: Path) -> list[ValidationPoint]:
    """The manifest's points, each read from its results.csv; a one-line error names a missing file or column."""
    rows = read_rows(manifest)
    missing = {"series", "frames", "results"} - set(rows[0] if rows else {})
    if missing:
        raise SystemExit(
            f"{manifest}: needs the columns series, frames, results (missing: {', '.join(sorted(missing))})"
        )
    points = []
    for row in rows:
        path = Path(row["results"])
        if not path.is_file():
            raise SystemExit(f"{manifest}: no results file {path}")
        results = read_rows(path)
        points.append(
            ValidationPoint(
                row["series"],
                int(float(row["frames"])),
                {r["terrain"]: float(r["success_rate"]) for r in results},
                {r["terrain"]: float(r["success_rate_se"]) for r in results},
            )
        )
    return points


def plot_scaling_curve(pretrain_csv: Path, points: list[ValidationPoint], out_png: Path) -> None:
    rows = read_rows(pretrain_csv)
    if not rows:
        raise SystemExit(f"{pretrain_csv}: no rows")
    fig, (fit_ax, success_ax) = plt.subplots(1, 2, figsize=(13, 4.5), sharex=True)
    draw_phase_0_fit(fit_ax, rows)
    fit_ax.set_title("phase 0: held-out fit (terrain 3000)")
    for index, series in enumerate(dict.fromkeys(p.series for p in points)):
        mine = sorted((p for p in points if p.series == series), key=lambda p: p.frames)
        frames = [p.frames for p in mine]
        colour = f"C{index}"
        success_ax.errorbar(
            frames,
            [100 * p.mean for p in mine],
            [100 * p.mean_error for p in mine],
            fmt="-o",
            color=colour,
            capsize=3,
            label=f"{series}: mean of the types",
        )
        success_ax.errorbar(
            frames,
            [100 * p.rates[p.worst] for p in mine],
            [100 * p.errors[p.worst] for p in mine],
            fmt="--s",
            color=colour,
            capsize=3,
            label=f"{series}: worst type",
        )
        for p in mine:
            success_ax.annotate(
                p.worst,
                (p.frames, 100 * p.rates[p.worst]),
                textcoords="offset points",
                xytext=(4, -10),
                fontsize=7,
                color=colour,
            )
    success_ax.set_xscale("log")
    success_ax.set_ylim(0, 100)
    success_ax.set_xlabel("phase-0 frames of the milestone DAgger started from")
    success_ax.set_ylabel("success on the validation terrain (%)")
    success_ax.set_title("closed loop: terrain 4000, 64 episodes a type")
    success_ax.grid(alpha=0.3)
    success_ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out_png, dpi=100)
    plt.close(fig)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("pretrain_csv", type=Path)
    parser.add_argument("manifest", type=Path, help="CSV: series, frames, results")
    parser.add_argument("--out", type=Path, required=True, help="the PNG to write")
    args = parser.parse_args(argv)
    points = read_validations(args.manifest)
    for p in points:
        types = " ".join(f"{name} {100 * rate:.1f}" for name, rate in sorted(p.rates.items()))
        print(f"{p.series} @ {p.frames} frames: {types} (mean {100 * p.mean:.1f} +- {100 * p.mean_error:.1f} %)")
    plot_scaling_curve(args.pretrain_csv, points, args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
