"""Event count frames as pictures: red for positive events, blue for negative, on black.

One colouring for every place that shows events (the recordings' camera image, ``sensor-preview``'s strip), so they
read alike wherever they are opened.
"""

from __future__ import annotations

import numpy as np


def event_rgb(counts: np.ndarray, saturate: float = 3.0) -> np.ndarray:
    """(2, H, W) counts -> (H, W, 3) image on black: red for positive, blue for negative events, full at
    ``saturate``."""
    pos = np.clip(counts[0] / saturate, 0, 1)
    neg = np.clip(counts[1] / saturate, 0, 1)
    return np.stack([pos, 0.15 * np.minimum(pos, neg), neg], axis=-1)
