# Only gap tracks, at 10 difficulty levels.
types: [gap]
columns_per_type: 2
