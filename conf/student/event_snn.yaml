# ES-Parkour: event frames, spiking encoder and actor; the events enter as T binary time-bin maps,
# so the stem sees spikes too (see README, energy-report).
name: event_snn
input: events
spiking: true
input_coding: time_bins
