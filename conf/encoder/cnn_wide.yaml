# @package student
# The cnn at twice its channels and hidden units (3.5 M parameters): the wider cnn of issue #43's encoder comparison.
encoder: cnn_wide
