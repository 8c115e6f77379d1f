// Counter-based random numbers and band-limited procedural texture.
//
// Everything random in the simulator is a pure function of integer keys
// (seed, camera, frame, pixel, lattice cell, ...) through a 64-bit mixing hash,
// never a stateful generator shared between threads. So output does not
// depend on the number of threads or on scheduling.
//
// Texture functions take a `footprint` (the size in metres that one pixel
// covers on the surface): detail finer than about two footprints is faded
// out, so far surfaces do not alias (a pixel samples one ray only).
#pragma once

#include <cmath>
#include <cstdint>

namespace omnislam::sim {

/// splitmix64 finaliser: a bijective 64-bit mix with good avalanche.
inline std::uint64_t mix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}
inline std::uint64_t hash_combine(std::uint64_t h, std::uint64_t v) { return mix64(h ^ mix64(v)); }
inline std::uint64_t hash_keys(std::uint64_t a, std::uint64_t b) { return hash_combine(mix64(a), b); }
inline std::uint64_t hash_keys(std::uint64_t a, std::uint64_t b, std::uint64_t c) {
  return hash_combine(hash_keys(a, b), c);
}
inline std::uint64_t hash_keys(std::uint64_t a, std::uint64_t b, std::uint64_t c,
                               std::uint64_t d) {
  return hash_combine(hash_keys(a, b, c), d);
}

/// Uniform in [0, 1) from the top 53 bits.
inline double to_unit(std::uint64_t h) { return static_cast<double>(h >> 11) * 0x1.0p-53; }

/// Standard normal from one hash (Box-Muller on two derived uniforms).
inline double to_normal(std::uint64_t h) {
  const double u1 = 1.0 - to_unit(h);  // (0, 1]
  const double u2 = to_unit(mix64(h ^ 0xda942042e4dd58b5ULL));
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

/// Approximately standard normal (sum of four 16-bit uniforms, Irwin-Hall,
/// unit variance, bounded to +-3.46): cheap per-pixel image noise.
inline double to_normal_fast(std::uint64_t h) {
  const double sum = static_cast<double>((h & 0xffff) + ((h >> 16) & 0xffff) + ((h >> 32) & 0xffff) +
                                         (h >> 48)) /
                     65536.0;
  return (sum - 2.0) * 1.7320508075688772;
}

namespace detail {
inline std::uint64_t lattice(std::uint64_t seed, std::int64_t ix, std::int64_t iy) {
  return mix64(seed ^ (static_cast<std::uint64_t>(ix) * 0x8cb92ba72f3d8dd7ULL) ^
               (static_cast<std::uint64_t>(iy) * 0xd6e8feb86659fd93ULL));
}
inline double fade(double t) { return t * t * t * (t * (t * 6.0 - 15.0) + 10.0); }
inline double clamp01(double x) { return x < 0.0 ? 0.0 : (x > 1.0 ? 1.0 : x); }
}  // namespace detail

/// 32-bit lattice hash (lowbias32 finaliser), cheaper than mix64 for noise.
inline std::uint32_t lattice32(std::uint32_t seed, std::int64_t ix, std::int64_t iy) {
  std::uint32_t x = seed ^ (static_cast<std::uint32_t>(ix) * 0x27d4eb2dU) ^
                    (static_cast<std::uint32_t>(iy) * 0x165667b1U);
  x ^= x >> 16;
  x *= 0x7feb352dU;
  x ^= x >> 15;
  x *= 0x846ca68bU;
  x ^= x >> 16;
  return x;
}

/// 2D value noise in [-1, 1] with quintic interpolation (C2), lattice step 1.
inline double value_noise(std::uint64_t seed, double x, double y) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
  const double tx = detail::fade(x - fx), ty = detail::fade(y - fy);
  const auto s32 = static_cast<std::uint32_t>(seed ^ (seed >> 32));
  constexpr double k = 1.0 / 4294967296.0;
  const double v00 = lattice32(s32, ix, iy) * k;
  const double v10 = lattice32(s32, ix + 1, iy) * k;
  const double v01 = lattice32(s32, ix, iy + 1) * k;
  const double v11 = lattice32(s32, ix + 1, iy + 1) * k;
  const double a = v00 + (v10 - v00) * tx, b = v01 + (v11 - v01) * tx;
  return 2.0 * (a + (b - a) * ty) - 1.0;
}

/// Weight of a feature of size `wavelength` seen with pixel footprint `fp`:
/// 1 when it spans >= 4 pixels, 0 at <= 2 pixels (Nyquist), linear between.
inline double band_weight(double wavelength, double fp) {
  if (fp <= 0.0) return 1.0;
  return detail::clamp01(wavelength / (2.0 * fp) - 1.0);
}

/// Multi-octave value noise (fBm): octaves from `wavelength0` down by
/// halves, amplitude ~ wavelength^0.32 (rich fine detail), normalised
/// so the unfiltered sum lies in about [-1, 1]. Band-limited by `fp`.
inline double fbm(std::uint64_t seed, double u, double v, double wavelength0, int octaves,
                  double fp) {
  double sum = 0.0, norm = 0.0, wl = wavelength0, amp = 1.0;
  for (int o = 0; o < octaves; ++o) {
    const double w = band_weight(wl, fp);
    norm += amp;
    if (w <= 0.0) {  // filtered out (mean 0); finer octaves too
      amp *= 0.8;
      wl *= 0.5;
      continue;
    }
    // Rotate each octave a little so lattice axes do not line up.
    const double c = 0.8 * (o & 1 ? 1.0 : -1.0), s = 0.6;
    const double ru = (c * u - s * v) / wl, rv = (s * u + c * v) / wl;
    sum += w * amp * value_noise(hash_keys(seed, static_cast<std::uint64_t>(o)), ru, rv);
    wl *= 0.5;
    amp *= 0.8;  // 2^-0.32
  }
  return norm > 0.0 ? sum / norm * 2.0 : 0.0;
}

/// Sparse marks: in each cell of size `cell` (metres, texture space), with
/// probability `density`, one disc or rotated rectangle of random size, position
/// and tone inside the cell. Returns the signed tone offset in [-1, 1] times
/// the anti-aliased coverage (edge filtered over the footprint; marks smaller
/// than ~2 footprints fade out). Cells are independent: not periodic.
inline double marks(std::uint64_t seed, double u, double v, double cell, double density,
                    double fp) {
  const double gu = u / cell, gv = v / cell;
  const double cu = std::floor(gu), cv = std::floor(gv);
  const std::uint64_t h = detail::lattice(seed, static_cast<std::int64_t>(cu),
                                          static_cast<std::int64_t>(cv));
  if (to_unit(h) >= density) return 0.0;
  const std::uint64_t h1 = mix64(h), h2 = mix64(h1), h3 = mix64(h2), h4 = mix64(h3),
                      h5 = mix64(h4), h6 = mix64(h5);
  const double radius = 0.12 + 0.3 * to_unit(h1);  // in cells, <= 0.42
  const double px = radius + (1.0 - 2.0 * radius) * to_unit(h2);
  const double py = radius + (1.0 - 2.0 * radius) * to_unit(h3);
  const double tone = (to_unit(h4) < 0.5 ? -1.0 : 1.0) * (0.45 + 0.55 * to_unit(h5));
  const double du = gu - cu - px, dv = gv - cv - py;
  double sd;  // signed distance in cells, positive inside
  if (to_unit(h6) < 0.45) {
    sd = radius - std::sqrt(du * du + dv * dv);
  } else {
    // Orientation from a hashed unit vector (no trigonometry per pixel).
    const std::uint64_t h7 = mix64(h6);
    double ca = to_unit(h7) * 2.0 - 1.0, sa = to_unit(mix64(h7)) + 0.05;
    const double inv = 1.0 / std::sqrt(ca * ca + sa * sa);
    ca *= inv;
    sa *= inv;
    const double lu = std::fabs(ca * du + sa * dv), lv = std::fabs(-sa * du + ca * dv);
    const double aspect = 0.12 + 0.88 * to_unit(mix64(h6 ^ 1));  // down to thin strokes
    sd = std::fmin(radius * 0.75 - lu, radius * 0.75 * aspect - lv);
  }
  const double fp_cells = fp / cell;
  const double size_weight = band_weight(radius * cell, fp);
  if (size_weight <= 0.0) return 0.0;
  const double coverage =
      fp_cells > 0.0 ? detail::clamp01(sd / fp_cells + 0.5) : (sd > 0.0 ? 1.0 : 0.0);
  return tone * coverage * size_weight;
}

}  // namespace omnislam::sim
