"""MeanFuser policy plugin."""
