# Extreme Parkour's depth student: depth frames, ANN.
name: depth_ann
input: depth
spiking: false
