# @package student
# The paper's "MLP (8.01 M)" encoder: the same network as cnn.
encoder: mlp
