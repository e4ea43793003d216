# Only hurdle tracks, at 10 difficulty levels.
types: [hurdle]
columns_per_type: 2
