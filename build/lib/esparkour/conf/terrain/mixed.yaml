# All five terrain types side by side, one column each, 10 difficulty levels.
types: [gap, step, hurdle, parkour, flat]
columns_per_type: 1
