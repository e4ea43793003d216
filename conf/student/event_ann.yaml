# Ablation: the same event input and networks with ELU instead of spiking neurons.
name: event_ann
input: events
spiking: false
