"""How far more phase-0 frames would take the encoder's fit: a saturating power law through a run's curve.

The held-out R^2 of a streamed phase 0 (``pretrain.csv``, one row per ``distill.pretrain_report_every`` frames) is
fitted as R^2 = a - b (frames / 1 M)^-c: ``a`` is the fit more frames tend to, and the law's value at a frame count
says what a longer run would buy (issue #43: "if the curve flattens below the target, the closing note shows the
curve, its fit, and which lever it points to next"). Least squares, exact in a and b for each c of a grid.

    python -m esparkour.reports.saturation campaigns/event_snn/pretrain.csv [--column held_out_r2] [--at 2e6 4e6]

prints the law, its rms residual and its values at ``--at``, with a JSON last line.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from esparkour.reports.metrics import read_rows

UNIT = 1e6  # frames are counted in millions in the law
EXPONENTS = np.linspace(0.05, 3.0, 591)  # the grid of c


@dataclass(frozen=True)
class SaturatingFit:
    limit: float  # a
    scale: float  # b
    exponent: float  # c
    rms: float  # of the residuals at the fitted points
    points: int

    def at(self, frames: float) -> float:
        return self.limit - self.scale * (frames / UNIT) ** -self.exponent

    def __str__(self) -> str:
        return (
            f"R^2 = {self.limit:.3f} - {self.scale:.3f} (frames / 1 M)^-{self.exponent:.2f} "
            f"(rms {self.rms:.4f}, {self.points} points)"
        )


def fit_saturating(frames: np.ndarray, values: np.ndarray) -> SaturatingFit:
    """The least-squares law through (frames, values); at least 3 points of distinct frame counts."""
    x, y = np.asarray(frames, dtype=float) / UNIT, np.asarray(values, dtype=float)
    keep = np.isfinite(y) & (x > 0)
    x, y = x[keep], y[keep]
    if len(np.unique(x)) < 3:
        raise ValueError(f"a saturating fit needs at least 3 frame counts with a value, got {len(np.unique(x))}")
    best: SaturatingFit | None = None
    for c in EXPONENTS:
        design = np.stack([np.ones_like(x), -(x**-c)], 1)
        (a, b), *_ = np.linalg.lstsq(design, y, rcond=None)
        rms = float(np.sqrt(np.mean((design @ np.array([a, b]) - y) ** 2)))
        if best is None or rms < best.rms:
            best = SaturatingFit(float(a), float(b), float(c), rms, len(x))
    return best


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("pretrain_csv", type=Path)
    parser.add_argument("--column", default="held_out_r2", help="a column of pretrain.csv (held_out_hurdle_r2 ...)")
    parser.add_argument("--at", type=float, nargs="*", default=[2e6, 4e6], help="frame counts to read the law at")
    args = parser.parse_args(argv)
    rows = read_rows(args.pretrain_csv)
    if not rows or args.column not in rows[0]:
        raise SystemExit(f"{args.pretrain_csv}: no column {args.column!r}")
    fit = fit_saturating(
        np.array([float(r["frames"]) for r in rows]),
        np.array([float(r[args.column]) if r[args.column] not in ("", None) else np.nan for r in rows]),
    )
    print(f"{args.column}: {fit}")
    for frames in args.at:
        print(f"  at {frames / UNIT:g} M frames: {fit.at(frames):.3f}")
    print(
        json.dumps(
            {
                "column": args.column,
                "limit": round(fit.limit, 4),
                "scale": round(fit.scale, 4),
                "exponent": round(fit.exponent, 3),
                "rms": round(fit.rms, 5),
                "points": fit.points,
                "at": {f"{frames:.0f}": round(fit.at(frames), 4) for frames in args.at},
            }
        )
    )


if __name__ == "__main__":
    main()
