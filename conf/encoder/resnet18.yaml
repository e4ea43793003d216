# @package student
# Spiking ResNet-18 (11.19 M parameters), the paper's encoder.
encoder: resnet18
