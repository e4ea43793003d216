"""Training curves as a PNG against env steps: reward and terrain level (teacher) or losses and mixing (distillation),
and success per terrain type."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from esparkour.reports.metrics import read_rows  # noqa: E402


def _column(rows: list[dict], key: str) -> list[float]:
    return [float(r[key]) if r.get(key) not in (None, "") else float("nan") for r in rows]


def _rolling_mean(values: list[float], window: int) -> list[float]:
    """The mean of the last ``window`` values at each point, skipping NaN (iterations where no episode ended)."""
    out = []
    for i in range(len(values)):
        finite = [x for x in values[max(0, i - window + 1) : i + 1] if x == x]
        out.append(sum(finite) / len(finite) if finite else float("nan"))
    return out


SUCCESS_WINDOW = 50  # iterations: one iteration's success is a handful of episodes per type, 0 or 1 as often as not


def plot_training_curves(metrics_csv: Path, out_png: Path) -> None:
    rows = read_rows(metrics_csv)
    if not rows:
        return
    steps = [float(r["env_steps"]) / 1e6 for r in rows]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4))
    keys = rows[-1].keys()
    losses = [k for k in keys if k.endswith("_loss")]
    if losses:  # a distillation
        for k in losses:
            axes[0].semilogy(steps, _column(rows, k), label=k)
        if "scan_variance" in keys:  # what the scan loss of a constant guess would be
            axes[0].semilogy(steps, _column(rows, "scan_variance"), "k:", label="scan_variance")
        axes[0].set_title("distillation losses")
        for k in ("beta", "teacher_fraction"):
            axes[1].plot(steps, _column(rows, k), label=k)
        axes[1].set_title("who acts (teacher probability)")
    else:
        axes[0].plot(steps, _column(rows, "mean_reward"))
        axes[0].set_title("mean episode reward")
        for k in [k for k in keys if k.startswith("level_")] or ["terrain_level"]:
            axes[1].plot(steps, _column(rows, k), label=k.replace("level_", ""))
        axes[1].set_title("terrain level (curriculum)")
    for ax in axes[:2]:
        if ax.get_legend_handles_labels()[0]:  # the teacher's reward panel has one unlabelled curve
            ax.legend(fontsize=8)
    for k in [k for k in keys if k.startswith("success_")]:
        axes[2].plot(steps, _rolling_mean(_column(rows, k), SUCCESS_WINDOW), label=k.replace("success_", ""))
    axes[2].set_title(f"success of finished episodes (mean of {SUCCESS_WINDOW} iterations)")
    axes[2].legend(fontsize=8)
    for ax in axes:
        ax.set_xlabel("env steps (M)")
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out_png, dpi=100)
    plt.close(fig)


def draw_phase_0_fit(ax, rows: list[dict], type_names: list[str] | None = None) -> None:
    """Phase 0's held-out R^2 on ``ax`` against log frames: overall and per terrain type, except a type whose scandots
    hardly vary (under 1 % of the overall variance: flat ground, 9e-5 m^2 against 0.030), where R^2 divides by almost
    nothing and reads -10 for an error that costs nothing."""
    frames = [float(r["frames"]) for r in rows]
    types = type_names or sorted(
        {
            k[len("held_out_") : -len("_r2")]
            for k in rows[-1]
            if k.startswith("held_out_") and k.endswith("_r2") and k != "held_out_r2"
        }
    )
    ax.semilogx(frames, _column(rows, "held_out_r2"), "k-o", lw=2, label="all in-view scandots")
    overall = float(rows[-1]["held_out_variance"])
    for name in types:
        variance = rows[-1].get(f"held_out_{name}_variance")
        if variance not in (None, "") and float(variance) >= 0.01 * overall:
            ax.semilogx(frames, _column(rows, f"held_out_{name}_r2"), "-o", ms=3, label=name)
    ax.axhline(0.0, color="grey", lw=0.8, ls=":")
    ax.set_xlabel("fresh teacher-driven frames")
    ax.set_ylabel("held-out R^2 of the in-view scandots")
    ax.legend(fontsize=8)


def plot_phase_0_curve(pretrain_csv: Path, out_png: Path, type_names: list[str] | None = None) -> None:
    """Phase 0's held-out fit against fresh frames (``pretrain.csv``): R^2 overall and per terrain type, log frames.
    The worst type decides whether a student reaches its teacher, so each type gets its own line."""
    rows = read_rows(pretrain_csv)
    if not rows:
        return
    fig, ax = plt.subplots(figsize=(7, 4.5))
    draw_phase_0_fit(ax, rows, type_names)
    ax.set_title("phase 0: fit on held-out frames of a terrain it never trains on")
    fig.tight_layout()
    fig.savefig(out_png, dpi=110)
    plt.close(fig)
