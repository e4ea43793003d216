# @package student
# Extreme Parkour's convolutions with average pooling before each nonlinearity (0.88 M parameters): the CPU default.
encoder: cnn
