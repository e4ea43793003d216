# @package student
# The paper's "MLP (8.01 M)" encoder: Extreme Parkour's depth backbone as published.
encoder: mlp
