# @package student
# Extreme Parkour's depth backbone (= mlp, the paper's "MLP (8.01 M)"): the CPU default.
encoder: cnn
