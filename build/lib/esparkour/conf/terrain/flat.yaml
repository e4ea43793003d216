# Only flat tracks, at 10 difficulty levels.
types: [flat]
columns_per_type: 2
