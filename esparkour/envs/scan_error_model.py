"""A student's scandot errors as a linear-Gaussian model fitted to its own rollouts, for the teacher's actor.

Why: a teacher fine-tuned on ``env.scan_noise``'s parametric degradation (shift, blur, gain, white noise) kept gaining
on that degradation but stopped gaining on a real student's estimates (``models/teacher_scan_noise/README.md``): those
errors are not the student's. This model is fitted to a student's own (truth, estimate) pairs instead
(``python -m esparkour.diagnostics.scan_errors``), per terrain type k:

    estimate_t = A_k truth_t + b_k + r_t,    r_t = rho_k r_(t-1) + sqrt(1 - rho_k^2) L_k e_t,    e_t ~ N(0, I)

``A_k`` (ridge least squares) is how the estimate spreads, shrinks and moves what is there; ``b_k`` its bias; the
residual ``r`` keeps the fitted spatial covariance ``L_k L_k^T`` at every step and the fitted lag-one correlation
``rho_k`` from one policy step to the next, as a student's errors persist over many steps.
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

FIELDS = ("types", "gain", "bias", "rho", "chol", "fit_r2", "source")


@dataclass
class ScanErrorModel:
    types: tuple[str, ...]  # terrain types, in the order of the arrays' first axis
    gain: np.ndarray  # (K, D, D): A_k
    bias: np.ndarray  # (K, D): b_k
    rho: np.ndarray  # (K,): the residual's lag-one correlation, per policy step
    chol: np.ndarray  # (K, D, D): lower Cholesky factor of the residual's covariance
    fit_r2: np.ndarray  # (K,): share of the estimate's variance the linear part explains
    source: str = ""  # the student checkpoint it was fitted to

    def save(self, path: Path) -> None:
        np.savez_compressed(
            path,
            types=np.array(self.types),
            gain=self.gain,
            bias=self.bias,
            rho=self.rho,
            chol=self.chol,
            fit_r2=self.fit_r2,
            source=np.array(self.source),
        )

    @classmethod
    def load(cls, path: str | Path) -> "ScanErrorModel":
        """Read a model written by ``save``; a missing, unreadable or inconsistent file raises ValueError naming it."""
        path = Path(path)
        if not path.is_file():
            raise ValueError(
                f"scan error model not found: {path} (fit one with `python -m esparkour.diagnostics.scan_errors`)"
            )
        try:
            with np.load(path, allow_pickle=False) as data:
                missing = [k for k in FIELDS if k not in data.files]
                if missing:
                    raise ValueError(f"lacks {', '.join(missing)}")
                model = cls(
                    tuple(str(t) for t in data["types"]),
                    *(data[k].astype(np.float64) for k in FIELDS[1:-1]),
                    source=str(data["source"]),
                )
        except (OSError, EOFError, ValueError, KeyError, zipfile.BadZipFile) as err:
            raise ValueError(f"{path} is not a scan error model: {err}") from err
        k, d = len(model.types), model.bias.shape[-1]
        shapes = {"gain": (k, d, d), "bias": (k, d), "rho": (k,), "chol": (k, d, d), "fit_r2": (k,)}
        for name, shape in shapes.items():
            value = getattr(model, name)
            if value.shape != shape or not np.isfinite(value).all():
                raise ValueError(
                    f"{path} is not a scan error model: {name} has shape {value.shape} (expected {shape}) "
                    f"or non-finite values"
                )
        if ((model.rho < 0) | (model.rho >= 1)).any():
            raise ValueError(f"{path} is not a scan error model: rho {model.rho} outside [0, 1)")
        return model

    def type_index(self, names: Sequence[str]) -> np.ndarray:
        """Each name's index in ``types``; a terrain type the model was not fitted on raises ValueError."""
        unknown = sorted(set(names) - set(self.types))
        if unknown:
            raise ValueError(
                f"the scan error model ({self.source or 'unnamed'}) has no errors for terrain type(s) "
                f"{', '.join(unknown)}: it was fitted on {', '.join(self.types)}"
            )
        return np.array([self.types.index(n) for n in names], dtype=np.int64)


def fit_error_model(
    truth: np.ndarray,
    estimate: np.ndarray,
    types: Sequence[str],
    fresh: np.ndarray,
    ridge: float = 1e-3,
    source: str = "",
) -> ScanErrorModel:
    """Fit the model to rollouts: ``truth`` and ``estimate`` (S steps, N robots, D scandots), each robot's terrain type
    (N,), and ``fresh`` (S, N), true where a robot's step began a new episode (no lag pair across it).

    ``ridge`` is relative to the truth's mean variance, so a type with little relief (flat ground) stays well posed."""
    steps, robots, dim = truth.shape
    types = np.asarray(types)
    names = tuple(sorted(set(types.tolist())))
    out = {k: [] for k in ("gain", "bias", "rho", "chol", "fit_r2")}
    for name in names:
        m = types == name
        x, y = truth[:, m].reshape(-1, dim).astype(np.float64), estimate[:, m].reshape(-1, dim).astype(np.float64)
        mx, my = x.mean(0), y.mean(0)
        xc, yc = x - mx, y - my
        cxx, cxy = xc.T @ xc / len(x), xc.T @ yc / len(x)
        reg = ridge * max(np.trace(cxx) / dim, 1e-6)
        gain = np.linalg.solve(cxx + reg * np.eye(dim), cxy).T
        residual = yc - xc @ gain.T
        cov = residual.T @ residual / len(x)
        r = residual.reshape(steps, int(m.sum()), dim)
        pairs = ~fresh[1:, m]  # (S-1, n): step t continues the episode of step t-1
        lagged = (r[1:] * r[:-1]).sum(2)[pairs].sum()
        rho = float(np.clip(lagged / max((r[:-1] ** 2).sum(2)[pairs].sum(), 1e-12), 0.0, 0.999))
        jitter = 1e-9 + 1e-6 * np.trace(cov) / dim
        out["gain"].append(gain)
        out["bias"].append(my - gain @ mx)
        out["rho"].append(rho)
        out["chol"].append(np.linalg.cholesky(cov + jitter * np.eye(dim)))
        out["fit_r2"].append(1.0 - (residual**2).sum() / max((yc**2).sum(), 1e-12))
    return ScanErrorModel(names, **{k: np.array(v) for k, v in out.items()}, source=source)


class FittedScanErrors:
    """Per-robot errors drawn from a ``ScanErrorModel``: the AR residual each robot carries, its type by its column."""

    def __init__(self, model: ScanErrorModel, column_types: Sequence[str], num_envs: int, rng: np.random.Generator):
        self.model, self.rng = model, rng
        self.type_of_column = model.type_index(column_types)
        self.residual = np.zeros((num_envs, model.bias.shape[1]))

    def _draw(self, kinds: np.ndarray) -> np.ndarray:
        """Stationary residuals (n, D) for robots of the given model types: L_k e."""
        e = self.rng.standard_normal((len(kinds), self.residual.shape[1]))
        for k in np.unique(kinds):
            m = kinds == k
            e[m] = e[m] @ self.model.chol[k].T
        return e

    def reset(self, ids: np.ndarray, columns: np.ndarray) -> None:
        """A fresh residual for robots starting an episode, drawn from its stationary law."""
        self.residual[ids] = self._draw(self.type_of_column[columns])

    def apply(self, values: np.ndarray, columns: np.ndarray, degraded: np.ndarray) -> np.ndarray:
        """Advance every robot's residual one step and return ``values`` (N, D) with the degraded robots' rows replaced
        by A_k values + b_k + r; a loop over the K terrain types, not over robots."""
        kinds = self.type_of_column[columns]
        rho = self.model.rho[kinds][:, None]
        self.residual = rho * self.residual + np.sqrt(1.0 - rho**2) * self._draw(kinds)
        out = values.astype(np.float64)
        for k in np.unique(kinds[degraded]):
            m = degraded & (kinds == k)
            out[m] = values[m] @ self.model.gain[k].T + self.model.bias[k] + self.residual[m]
        return out.astype(values.dtype)
