budget:
  total_budget: 600
  min_quota: 20
  weight_inlier: 0.5
