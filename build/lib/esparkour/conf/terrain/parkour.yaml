# Only parkour tracks, at 10 difficulty levels.
types: [parkour]
columns_per_type: 2
