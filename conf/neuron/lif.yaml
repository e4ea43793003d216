# Leaky integrate-and-fire: V = beta V + gamma I (tau = 2: beta = gamma = 0.5, spikingjelly's default).
kind: lif
beta: 0.5
gamma: 0.5
v_threshold: 1.0
v_reset: 0.0
