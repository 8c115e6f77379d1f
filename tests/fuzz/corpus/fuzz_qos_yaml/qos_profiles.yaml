# QoS profiles, applied identically by both DDS backends (vendor defaults
# differ, so nothing is left to them). These are the built-in values
# (common/transport/qos.cpp); a deployment may change them or add profiles
# and point transport.qos_profiles_file (or OMNISLAM_QOS_PROFILES) here.
#
# Keys per profile:
#   reliability:         best_effort | reliable
#   durability:          volatile | transient_local (late joiners receive the last `depth` samples)
#   history:             keep_last | keep_all
#   depth:               samples kept with keep_last (>= 1)
#   max_samples:         most samples held with keep_all; a reliable writer then blocks
#   max_blocking_time_s: longest a reliable write may block on a full reader history [s]
profiles:
  sensor:        # images, LiDAR scans: newest wins, a slow reader drops frames
    reliability: best_effort
    durability: volatile
    history: keep_last
    depth: 2
  state:         # features, depth, quotas, poses, keyframes, map
    # transient local: a reader matched after a sample was written still gets
    # the last `depth` samples (measured: with volatile, a tracker's first
    # FeatureSet was lost to the budget manager when their endpoints matched
    # late at start-up, and the run differed from the in-process one)
    reliability: reliable
    durability: transient_local
    history: keep_last
    depth: 10
  calibration:   # rig calibration: a late joiner gets the current one
    reliability: reliable
    durability: transient_local
    history: keep_last
    depth: 1
  stream:        # lossless (lockstep replay, recording)
    reliability: reliable
    durability: volatile
    history: keep_all
    max_samples: 100000
    max_blocking_time_s: 5.0
  health:        # the last state of every service
    reliability: reliable
    durability: transient_local
    history: keep_last
    depth: 1
