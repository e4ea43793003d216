"""Sensors: the head depth camera, a synthetic intensity image, and event-camera simulators."""
