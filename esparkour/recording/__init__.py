"""Rollout recordings people open in the tools they already use: MCAP (Foxglove) and Rerun (.rrd)."""
