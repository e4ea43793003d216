# ES-Parkour: event frames, spiking encoder and actor.
name: event_snn
input: events
spiking: true
