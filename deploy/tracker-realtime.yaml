# Tracker settings for live operation of a full-size rig on a small computer
# (docs/tracker.md, "A tracker for real time"): 0.35x the tracker's CPU of
# the defaults at 1616x1232, and no less accurate on the ten sequences of its
# A/B (mean ATE 0.87x the defaults', 0.71-1.08x per sequence, 3 seeds each,
# measured after the depth stage's de-skew fix). Every other key keeps its
# default (docs/tracker.md lists them).
#
#   omnislam-launch deploy/launch/realtime.yaml --dataset DIR --set recording=live.mcap \
#       --set tracker_config=deploy/tracker-realtime.yaml
#   omnislam-tracker --camera 0 --tracker-config deploy/tracker-realtime.yaml
#   omnislam-inprocess DIR --config deploy/tracker-realtime.yaml
#   tools/bench-pipeline --modes live --config deploy/tracker-realtime.yaml
tracker:
  # each track starts at its predicted position (its displacement over the
  # last frame) and is refined on the full image only: KLT ~0.35x
  flow_prior: true
  flow_prior_levels: 0
  # an 11 px KLT window instead of 15: KLT ~0.5x more (the anchored
  # refinement, on by default, keeps the 15 px patch for the final position)
  klt_window_px: 11
  # at most 400 live features per camera (a full-size camera carries ~780
  # otherwise, of which the budget manager publishes ~100); detection tops
  # up the emptiest cells first: the tracker ~0.7x more
  max_live_features: 400
