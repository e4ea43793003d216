# Only step tracks, at 10 difficulty levels.
types: [step]
columns_per_type: 2
