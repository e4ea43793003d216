# @package student
# Extreme Parkour's depth backbone with a 3x3 max-pool before its FC (0.88 M parameters): the CPU default.
encoder: cnn
