"""Analyses built on the model: metrics, campaign, symbolic, frequency, report."""
