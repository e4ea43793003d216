# Integrate-and-fire (the paper's choice): beta = 1, hard reset to 0.
kind: if
v_threshold: 1.0
v_reset: 0.0
