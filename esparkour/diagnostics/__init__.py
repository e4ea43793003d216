"""Research probes: one-off measurements behind docs/findings, run as ``python -m esparkour.diagnostics.NAME``.

They answer questions the stages' outputs cannot (which scandot rows a policy reads, how its feet clear a bar, what
its recurrent state knows, which encoder reads a frame best, how a student's estimates err) and sit above the stages:
they drive the stages' worlds, and no stage imports them.
"""
