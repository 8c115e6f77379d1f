depth:
  angular_radius_rad: 0.01
  radius_per_beam_spacing: 1.5
