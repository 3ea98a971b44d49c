"""The sweep file the studies' tests share: two cases (one deterministic), two
realisations, a 0.01 s horizon, the observer bandwidth and the law set as factors: 4 points
of 3 realisations."""

SPEC_TEXT = """
[sweep]
cases = ["nominal", "light_model"]
reps = 2
seed = 3
duration = 0.01

[[factor]]
path = "observer.bandwidth_factor"
levels = [0.5, 1.0]

[[factor]]
path = "controllers"
levels = ["indi,ndi_ndo", "indi,ndi,ndi_ndo"]
"""
