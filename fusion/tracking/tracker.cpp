#include "fusion/tracking/tracker.hpp"

#include <algorithm>
#include <ctime>
#include <cmath>
#include <limits>
#include <numeric>

#include <Eigen/SVD>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "common/image/decode_gray.hpp"
#include "fusion/tracking/bearing_ransac.hpp"
#include "fusion/tracking/select.hpp"

namespace omnislam::tracking {
namespace {

double now_ms(TimingClock clock) {
  timespec ts{};
  clock_gettime(clock == TimingClock::ThreadCpu ? CLOCK_THREAD_CPUTIME_ID : CLOCK_MONOTONIC, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

bool usable(const cv::Mat& mask, float u, float v) {
  const int x = static_cast<int>(std::lround(u)), y = static_cast<int>(std::lround(v));
  if (x < 0 || y < 0 || x >= mask.cols || y >= mask.rows) return false;
  return mask.at<std::uint8_t>(y, x) != 0;
}

bool bearing_of(const Camera& camera, float u, float v, Eigen::Vector3f* b) {
  Eigen::Vector3d bd;
  if (!camera.unproject_fast(Eigen::Vector2d(u, v), &bd)) return false;
  *b = bd.cast<float>();
  return true;
}

// Level images of a pyramid built with derivatives: [img0, deriv0, img1, ...].
const cv::Mat& level_image(const std::vector<cv::Mat>& pyr) { return pyr[0]; }

}  // namespace

Result<cv::Mat> make_valid_mask(const Camera& camera, const TrackerConfig& config,
                                const cv::Mat& user_mask) {
  const int w = camera.width(), h = camera.height();
  if (!user_mask.empty()) {
    if (user_mask.type() != CV_8UC1)
      return fail("mask image: expected 8-bit single channel (non-zero = usable)");
    if (user_mask.cols != w || user_mask.rows != h)
      return fail(fmt::format("mask image: size {}x{} differs from the camera's {}x{}",
                              user_mask.cols, user_mask.rows, w, h));
  }
  cv::Mat mask(h, w, CV_8UC1, cv::Scalar(0));
  const int b = config.border_margin_px;
  const ValidArea& area = camera.valid_area();
  const double r_in = area.circle_radius - config.circle_margin_px;
  for (int y = b; y < h - b; ++y) {
    auto* row = mask.ptr<std::uint8_t>(y);
    for (int x = b; x < w - b; ++x) {
      if (!user_mask.empty() && user_mask.at<std::uint8_t>(y, x) == 0) continue;
      if (area.has_circle()) {
        const double du = x - area.circle_cx, dv = y - area.circle_cy;
        if (r_in <= 0 || du * du + dv * dv > r_in * r_in) continue;
      }
      Eigen::Vector3d bearing;
      if (!camera.unproject_fast(Eigen::Vector2d(x, y), &bearing)) continue;
      row[x] = 255;
    }
  }
  return mask;
}

Result<Tracker> Tracker::create(Camera camera, int camera_index, TrackerConfig config,
                                cv::Mat user_mask) {
  if (auto s = config.validate(); !s) return s.error();
  if (auto s = camera.validate(); !s) return s.error().context("tracker camera");
  if (camera_index < 0 || camera_index > 255)
    return fail(fmt::format("tracker: camera index must be in [0, 255], got {}", camera_index));
  if (user_mask.empty() && !config.mask_file.empty()) {
    auto mask = image::read_gray_file(config.mask_file);
    if (!mask) return mask.error().context("tracker.mask_file");
    user_mask = std::move(*mask);
  }
  Tracker t;
  camera.prepare_fast_unprojection();
  t.camera_ = std::move(camera);
  t.camera_index_ = camera_index;
  t.config_ = std::move(config);
  auto mask = make_valid_mask(t.camera_, t.config_, user_mask);
  if (!mask) return mask.error().context(t.config_.mask_file.empty() ? "tracker" : t.config_.mask_file);
  t.mask_ = std::move(*mask);
  const int c = t.config_.cell_size_px;
  t.grid_cols_ = (t.camera_.width() + c - 1) / c;
  t.grid_rows_ = (t.camera_.height() + c - 1) / c;
  t.cell_usable_.assign(static_cast<std::size_t>(t.grid_cols_) * t.grid_rows_, 0);
  for (int gy = 0; gy < t.grid_rows_; ++gy)
    for (int gx = 0; gx < t.grid_cols_; ++gx) {
      const cv::Rect r = cv::Rect(gx * c, gy * c, c, c) & cv::Rect(0, 0, t.mask_.cols, t.mask_.rows);
      t.cell_usable_[gy * t.grid_cols_ + gx] = cv::countNonZero(t.mask_(r)) > 0;
    }
  t.reset();
  // Touch both pyramid buffers now: their first use costs ~40 ms of page
  // faults each at 1616x1232 (measured: frames 0 and 1 took 62 and 70 ms
  // instead of ~25), which in a live run came on top of six trackers'
  // first frames at once.
  const cv::Mat blank(t.camera_.height(), t.camera_.width(), CV_8UC1, cv::Scalar(0));
  t.build_pyramid(blank, &t.pyramid_);
  t.build_pyramid(blank, &t.prev_pyramid_);
  if (t.config_.orb_enabled) {
    t.orb_ = cv::ORB::create(500, 1.2f, 1, t.config_.orb_patch_size, 0, 2, cv::ORB::HARRIS_SCORE,
                             t.config_.orb_patch_size, t.config_.fast_threshold);
  }
  return t;
}

Status Tracker::check_image(const cv::Mat& gray) const {
  if (gray.empty()) return fail("image is empty");
  if (gray.type() != CV_8UC1)
    return fail(fmt::format("image must be 8-bit grey (CV_8UC1), got OpenCV type {}", gray.type()));
  if (gray.cols != camera_.width() || gray.rows != camera_.height())
    return fail(fmt::format("image is {}x{}, the calibration says {}x{}", gray.cols, gray.rows,
                            camera_.width(), camera_.height()));
  // Sample every 4th pixel of the valid area.
  std::size_t n = 0, dark = 0, bright = 0;
  for (int y = 0; y < gray.rows; y += 4) {
    const auto* g = gray.ptr<std::uint8_t>(y);
    const auto* m = mask_.ptr<std::uint8_t>(y);
    for (int x = 0; x < gray.cols; x += 4) {
      if (!m[x]) continue;
      ++n;
      dark += g[x] <= kBlackLevel;
      bright += g[x] >= kSaturatedLevel;
    }
  }
  if (n == 0) return ok_status();
  if (dark > kBadPixelFraction * n)
    return fail(fmt::format("image is black ({:.1f}% of the valid pixels <= {})", 100.0 * dark / n,
                            kBlackLevel));
  if (bright > kBadPixelFraction * n)
    return fail(fmt::format("image is saturated ({:.1f}% of the valid pixels >= {})",
                            100.0 * bright / n, kSaturatedLevel));
  return ok_status();
}

cv::Point Tracker::cell_of(float u, float v) const {
  const int c = config_.cell_size_px;
  return {std::clamp(static_cast<int>(std::lround(u)) / c, 0, grid_cols_ - 1),
          std::clamp(static_cast<int>(std::lround(v)) / c, 0, grid_rows_ - 1)};
}

void Tracker::build_pyramid(const cv::Mat& gray, std::vector<cv::Mat>* pyr) const {
  const cv::Size win(config_.klt_window_px, config_.klt_window_px);
  cv::buildOpticalFlowPyramid(gray, *pyr, win, config_.pyramid_levels, true, cv::BORDER_REFLECT_101,
                              cv::BORDER_CONSTANT, false);
}

void Tracker::reset() {
  // The pyramid buffers stay (warmed in create()): only "no previous frame".
  have_previous_ = false;
  prev_stamp_ns_ = prev_interval_ns_ = 0;
  live_.clear();
  anchors_.clear();
  cell_count_after_scan_.assign(cell_usable_.size(), -1);
  cell_scan_age_.assign(cell_usable_.size(), 0);
}

const std::vector<cv::Mat>& Tracker::photometric_reference(const std::vector<cv::Mat>& pyr, TrackerFrame* out) {
  if (live_.empty()) return prev_pyramid_;
  // Box means around every live feature's previous position on the coarsest
  // level (a flow of tens of px is a few px there, so the boxes mostly see
  // the same surface), in the previous and the current image; the gain is
  // the median ratio (features on moving or changing content are a minority).
  const int level = config_.pyramid_levels;
  const cv::Mat& a = prev_pyramid_[2 * level];
  const cv::Mat& b = pyr[2 * level];
  const double scale = 1.0 / (1 << level);
  constexpr int r = 2;  // 5 x 5 box
  std::vector<double> log_ratio;
  log_ratio.reserve(live_.size());
  for (const auto& f : live_) {
    const int x = static_cast<int>(std::lround(f.u * scale)), y = static_cast<int>(std::lround(f.v * scale));
    if (x < r || y < r || x + r >= a.cols || y + r >= a.rows) continue;
    int sa = 0, sb = 0;
    for (int dy = -r; dy <= r; ++dy) {
      const auto* pa = a.ptr<std::uint8_t>(y + dy);
      const auto* pb = b.ptr<std::uint8_t>(y + dy);
      for (int dx = -r; dx <= r; ++dx) sa += pa[x + dx], sb += pb[x + dx];
    }
    constexpr int n = (2 * r + 1) * (2 * r + 1);
    // Away from black and saturation, where brightness is not proportional.
    if (sa < 16 * n || sa > 240 * n || sb < 8 * n || sb > 247 * n) continue;
    log_ratio.push_back(std::log(static_cast<double>(sb) / sa));
  }
  if (log_ratio.size() < 10) return prev_pyramid_;
  const auto mid = log_ratio.begin() + static_cast<std::ptrdiff_t>(log_ratio.size() / 2);
  std::nth_element(log_ratio.begin(), mid, log_ratio.end());
  const double gain = std::exp(*mid);
  out->photometric.gain = gain;
  out->photometric.fitted = true;
  if (std::fabs(gain - 1.0) <= config_.gain_compensation_min_change) return prev_pyramid_;
  // The previous pyramid is not needed past this point (this frame tracks
  // from the compensated one, and its buffers take the next frame's
  // pyramid): build the compensated pyramid in its buffers. A pyramid of
  // their own cost 13.4 MiB per 1616x1232 camera once any frame compensated.
  prev_pyramid_[0].convertTo(compensated_, CV_8U, gain, 0.0);
  build_pyramid(compensated_, &prev_pyramid_);
  out->photometric.compensated = true;
  return prev_pyramid_;
}

bool Tracker::predict_flow(float scale, std::vector<cv::Point2f>* prior) const {
  // The displacement of every feature tracked into the last frame, binned on
  // the grid; new features take the median of their 3x3 cells, else of all.
  std::vector<std::vector<cv::Point2f>> cell_flow(cell_usable_.size());
  std::vector<cv::Point2f> all;
  for (const auto& f : live_) {
    if (f.age == 0) continue;
    const cv::Point g = cell_of(f.u, f.v);
    cell_flow[g.y * grid_cols_ + g.x].emplace_back(f.flow_u, f.flow_v);
    all.emplace_back(f.flow_u, f.flow_v);
  }
  if (all.empty()) return false;  // nothing tracked yet: no motion to go by
  if (scale <= 0.0f) return false;  // after an outage: from scratch
  auto median = [](std::vector<cv::Point2f> v) {
    std::vector<float> x(v.size()), y(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) x[i] = v[i].x, y[i] = v[i].y;
    const auto mid = static_cast<std::ptrdiff_t>(v.size() / 2);
    std::nth_element(x.begin(), x.begin() + mid, x.end());
    std::nth_element(y.begin(), y.begin() + mid, y.end());
    return cv::Point2f(x[mid], y[mid]);
  };
  const cv::Point2f global = median(all);
  prior->assign(live_.size(), global);
  std::vector<cv::Point2f> near;
  for (std::size_t k = 0; k < live_.size(); ++k) {
    const Feature& f = live_[k];
    if (f.age > 0) {
      (*prior)[k] = cv::Point2f(f.flow_u, f.flow_v);
      continue;
    }
    const auto [gx, gy] = cell_of(f.u, f.v);
    near.clear();
    for (int y = std::max(0, gy - 1); y <= std::min(grid_rows_ - 1, gy + 1); ++y)
      for (int x = std::max(0, gx - 1); x <= std::min(grid_cols_ - 1, gx + 1); ++x) {
        const auto& v = cell_flow[y * grid_cols_ + x];
        near.insert(near.end(), v.begin(), v.end());
      }
    if (!near.empty()) (*prior)[k] = median(near);
  }
  if (scale != 1.0f)
    for (auto& d : *prior) d *= scale;
  return true;
}

void Tracker::track(const std::vector<cv::Mat>& prev_pyr, const std::vector<cv::Mat>& pyr, float flow_scale,
                    TrackerFrame* out, std::vector<Feature>* kept) {
  auto& counts = out->counts;
  counts.tracked_in = static_cast<int>(live_.size());
  if (live_.empty() || prev_pyr.empty()) return;
  double t0 = now_ms(clock_);
  const cv::Size win(config_.klt_window_px, config_.klt_window_px);
  const cv::TermCriteria crit(cv::TermCriteria::COUNT | cv::TermCriteria::EPS,
                              config_.klt_iterations, config_.klt_epsilon_px);
  std::vector<cv::Point2f> prev_pts, cur_pts, back_pts;
  prev_pts.reserve(live_.size());
  for (const auto& f : live_) prev_pts.emplace_back(f.u, f.v);
  std::vector<std::uint8_t> status, back_status;
  const bool fb = config_.fb_threshold_px > 0;
  std::vector<float> err;
  std::vector<cv::Point2f> prior;
  // The backward pass of the check from scratch on the full pyramid.
  const auto backward_from_scratch = [&] {
    cv::calcOpticalFlowPyrLK(pyr, prev_pyr, cur_pts, back_pts, back_status, err, win, config_.pyramid_levels, crit,
                             0, 1e-4);
  };
  if (!config_.flow_prior || !predict_flow(flow_scale, &prior)) {
    cv::calcOpticalFlowPyrLK(prev_pyr, pyr, prev_pts, cur_pts, status, err, win, config_.pyramid_levels, crit, 0,
                             1e-4);
    if (fb && config_.fb_levels < 0) {
      backward_from_scratch();
    } else if (fb) {
      back_pts = prev_pts;  // a consistent track lands where it started
      cv::calcOpticalFlowPyrLK(pyr, prev_pyr, cur_pts, back_pts, back_status, err, win, config_.fb_levels, crit,
                               cv::OPTFLOW_USE_INITIAL_FLOW, 1e-4);
    }
  } else {
    // From the prediction on flow_prior_levels levels, back symmetrically
    // (from the new position minus the predicted displacement): a consistent
    // track lands where it started. A failed track is lost (as without the
    // prior): tracking the failures again from scratch kept ~5 % more
    // tracks for twice the KLT time, most of them failing the check again.
    const int levels = config_.flow_prior_levels;
    cur_pts.resize(live_.size());
    for (std::size_t k = 0; k < live_.size(); ++k) cur_pts[k] = prev_pts[k] + prior[k];
    cv::calcOpticalFlowPyrLK(prev_pyr, pyr, prev_pts, cur_pts, status, err, win, levels, crit,
                             cv::OPTFLOW_USE_INITIAL_FLOW, 1e-4);
    if (fb && config_.flow_prior_backward_from_scratch) {
      backward_from_scratch();
    } else if (fb) {
      back_pts.resize(live_.size());
      for (std::size_t k = 0; k < live_.size(); ++k) back_pts[k] = cur_pts[k] - prior[k];
      cv::calcOpticalFlowPyrLK(pyr, prev_pyr, cur_pts, back_pts, back_status, err, win, levels, crit,
                               cv::OPTFLOW_USE_INITIAL_FLOW, 1e-4);
    }
  }
  out->timings.klt_ms = now_ms(clock_) - t0;

  t0 = now_ms(clock_);
  std::vector<Feature> moved;
  std::vector<Eigen::Vector3d> b_prev, b_cur;
  moved.reserve(live_.size());
  const double fb2 = config_.fb_threshold_px * config_.fb_threshold_px;
  std::vector<std::size_t> passed;  // tracks through KLT and the forward-backward check
  passed.reserve(live_.size());
  for (std::size_t k = 0; k < live_.size(); ++k) {
    if (!status[k] || !usable(mask_, cur_pts[k].x, cur_pts[k].y)) {
      ++counts.lost_klt;
      continue;
    }
    if (fb) {
      const double dx = back_pts[k].x - prev_pts[k].x, dy = back_pts[k].y - prev_pts[k].y;
      if (!back_status[k] || dx * dx + dy * dy > fb2) {
        ++counts.lost_fb;
        continue;
      }
    }
    passed.push_back(k);
  }
  if (config_.anchor_refinement) {
    const double ta = now_ms(clock_);
    for (std::size_t k : passed) refine_against_anchor(level_image(pyr), live_[k].id, &cur_pts[k], &counts);
    out->timings.anchor_ms = now_ms(clock_) - ta;
  }
  for (std::size_t k : passed) {
    if (config_.anchor_refinement && !usable(mask_, cur_pts[k].x, cur_pts[k].y)) {
      ++counts.lost_klt;
      continue;
    }
    Feature f = live_[k];
    f.u = cur_pts[k].x;
    f.v = cur_pts[k].y;
    f.flow_u = f.u - live_[k].u;
    f.flow_v = f.v - live_[k].v;
    if (!bearing_of(camera_, f.u, f.v, &f.bearing_cam)) {
      ++counts.lost_klt;
      continue;
    }
    b_prev.push_back(live_[k].bearing_cam.cast<double>());
    b_cur.push_back(f.bearing_cam.cast<double>());
    ++f.age;
    ++f.descriptor_age;
    moved.push_back(f);
  }
  BearingRansacOptions ro;
  ro.threshold_rad = config_.ransac_threshold_rad;
  ro.max_iterations = config_.ransac_max_iterations;
  ro.confidence = config_.ransac_confidence;
  ro.min_points = config_.ransac_min_points;
  ro.seed = config_.ransac_seed;
  const BearingRansacResult rr = ransac_essential(b_prev, b_cur, ro);
  out->timings.ransac_ms = now_ms(clock_) - t0 - out->timings.anchor_ms;

  // Older tracks first: of two that converged on one spot the younger goes,
  // and over-full cells lose their youngest.
  std::vector<int> order;
  for (std::size_t k = 0; k < moved.size(); ++k) {
    if (rr.inlier[k]) order.push_back(static_cast<int>(k));
    else ++counts.lost_ransac;
  }
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return moved[a].age != moved[b].age ? moved[a].age > moved[b].age : moved[a].id < moved[b].id;
  });
  std::vector<int> per_cell(cell_usable_.size(), 0);
  const int r = static_cast<int>(std::ceil(config_.min_distance_px));
  for (int k : order) {
    const Feature& f = moved[k];
    const int x = static_cast<int>(std::lround(f.u)), y = static_cast<int>(std::lround(f.v));
    const cv::Point g = cell_of(f.u, f.v);
    const int cell = g.y * grid_cols_ + g.x;
    if (occupancy_.at<std::uint8_t>(y, x) || per_cell[cell] >= config_.max_per_cell) {
      ++counts.lost_crowded;
      continue;
    }
    ++per_cell[cell];
    if (r > 0) cv::circle(occupancy_, cv::Point(x, y), r, cv::Scalar(255), cv::FILLED);
    kept->push_back(f);
  }
  std::sort(kept->begin(), kept->end(), [](const Feature& a, const Feature& b) { return a.id < b.id; });
  counts.tracked = static_cast<int>(kept->size());
}

void Tracker::refine_against_anchor(const cv::Mat& image, std::uint64_t id, cv::Point2f* position,
                                    TrackerCounts* counts) {
  const cv::Point2f klt = *position;
  auto it = anchors_.find(id);
  // An anchor is prepared at its first alignment (AnchorPatch::capture); one
  // that turns out unusable (no texture, an edge) is as if there was none.
  if (it != anchors_.end() && it->second.prepare()) {
    AnchorPatch& anchor = it->second;
    const AnchorPatch::Fit fit = anchor.align(image, klt, config_.anchor_iterations, config_.anchor_epsilon_px);
    const Eigen::JacobiSVD<Eigen::Matrix2d> svd(fit.A);
    const double s_max = svd.singularValues()(0), s_min = svd.singularValues()(1);
    const double dx = fit.position.x - klt.x, dy = fit.position.y - klt.y;
    if (fit.converged && fit.zncc >= config_.anchor_min_zncc &&
        dx * dx + dy * dy <= config_.anchor_max_shift_px * config_.anchor_max_shift_px &&
        s_max <= config_.anchor_max_scale && s_min >= 1.0 / config_.anchor_max_scale) {
      anchor.accept(fit);
      *position = fit.position;
      ++counts->anchored;
      return;
    }
    // Failed: KLT's position; the anchor is kept for the next frames unless
    // it failed more than anchor_patience_frames times in a row.
    if (anchor.fail() <= config_.anchor_patience_frames) {
      ++counts->unaligned;
      return;
    }
  }
  // No anchor yet, or the alignment failed too often: keep KLT's position, anchor there.
  ++counts->reanchored;
  AnchorPatch fresh;
  if (fresh.capture(image, klt, config_.anchor_window_px)) anchors_[id] = std::move(fresh);
  else anchors_.erase(id);
}

void Tracker::update_anchors(const cv::Mat& image, const std::vector<Feature>& live) {
  // `live` is sorted by id (the tracks by id, then the new corners with
  // larger ids).
  for (auto it = anchors_.begin(); it != anchors_.end();) {
    const auto pos = std::lower_bound(live.begin(), live.end(), it->first,
                                      [](const Feature& f, std::uint64_t id) { return f.id < id; });
    const bool alive = pos != live.end() && pos->id == it->first;
    it = alive ? std::next(it) : anchors_.erase(it);
  }
  for (const auto& f : live) {
    if (f.age != 0) continue;  // detected in this frame: a new id, no anchor yet
    AnchorPatch patch;
    if (patch.capture(image, cv::Point2f(f.u, f.v), config_.anchor_window_px)) anchors_.emplace(f.id, std::move(patch));
  }
}

void Tracker::detect(const cv::Mat& image, std::vector<Feature>* live, TrackerFrame* out,
                     std::vector<int>* new_indices) {
  const bool capped = config_.max_live_features > 0;
  const std::size_t max_live =
      capped ? static_cast<std::size_t>(config_.max_live_features) : std::numeric_limits<std::size_t>::max();
  if (live->size() >= max_live) return;  // at the cap: no search (the cells keep their search state)
  const int c = config_.cell_size_px;
  std::vector<int> per_cell(cell_usable_.size(), 0);
  for (const auto& f : *live) {
    const cv::Point g = cell_of(f.u, f.v);
    ++per_cell[g.y * grid_cols_ + g.x];
  }
  // The cells searched this frame, the emptiest first (raster order among equals).
  std::vector<int> search;
  for (int cell = 0; cell < static_cast<int>(cell_usable_.size()); ++cell) {
    if (!cell_usable_[cell]) continue;
    if (per_cell[cell] >= config_.max_per_cell) {
      cell_count_after_scan_[cell] = per_cell[cell];  // a loss from here triggers a search
      continue;
    }
    const bool scan = cell_count_after_scan_[cell] < 0 || per_cell[cell] < cell_count_after_scan_[cell] ||
                      ++cell_scan_age_[cell] >= config_.rescan_frames;
    if (!scan) continue;
    cell_scan_age_[cell] = 0;
    search.push_back(cell);
  }
  // Under a cap the emptiest cells are searched and served first, one corner
  // per cell and round; without one every cell fills to max_per_cell in
  // raster order (one round).
  if (capped)
    std::stable_sort(search.begin(), search.end(), [&](int a, int b) { return per_cell[a] < per_cell[b]; });

  // FAST in each searched cell; its corners strongest first.
  const cv::Rect full(0, 0, image.cols, image.rows);
  struct Corner {
    cv::Point p;
    float response;
  };
  std::vector<std::vector<Corner>> corners(search.size());
  std::vector<cv::KeyPoint> kps;
  for (std::size_t i = 0; i < search.size(); ++i) {
    const int gx = search[i] % grid_cols_, gy = search[i] / grid_cols_;
    const cv::Rect cell_rect = cv::Rect(gx * c, gy * c, c, c) & full;
    // FAST ignores 3 px at the ROI border: widen the ROI by that much.
    const cv::Rect roi = cv::Rect(cell_rect.x - 3, cell_rect.y - 3, cell_rect.width + 6,
                                  cell_rect.height + 6) & full;
    kps.clear();
    cv::FAST(image(roi), kps, config_.fast_threshold, config_.fast_nonmax);
    std::stable_sort(kps.begin(), kps.end(), [](const cv::KeyPoint& a, const cv::KeyPoint& b) {
      if (a.response != b.response) return a.response > b.response;
      if (a.pt.y != b.pt.y) return a.pt.y < b.pt.y;
      return a.pt.x < b.pt.x;
    });
    for (const auto& kp : kps) {
      const int x = static_cast<int>(kp.pt.x) + roi.x, y = static_cast<int>(kp.pt.y) + roi.y;
      if (cell_rect.contains(cv::Point(x, y)) && mask_.at<std::uint8_t>(y, x))
        corners[i].push_back({cv::Point(x, y), kp.response});
    }
  }
  // Top up. Capped: round n gives every searched cell with fewer than n
  // features its next free corner, until the cap, so the features stay
  // spread. Uncapped: one round in which each cell takes corners until it
  // has max_per_cell.
  const int r = static_cast<int>(std::ceil(config_.min_distance_px));
  std::size_t room = max_live - live->size();
  std::vector<std::size_t> next(search.size(), 0);
  const int rounds = capped ? config_.max_per_cell : 1;
  for (int round = 1; round <= rounds && room > 0; ++round) {
    const int target = capped ? round : config_.max_per_cell;
    for (std::size_t i = 0; i < search.size() && room > 0; ++i) {
      const int cell = search[i];
      while (per_cell[cell] < target && next[i] < corners[i].size()) {
        const Corner& k = corners[i][next[i]++];
        const cv::Point& p = k.p;
        if (occupancy_.at<std::uint8_t>(p.y, p.x)) continue;
        Feature f;
        f.u = static_cast<float>(p.x);
        f.v = static_cast<float>(p.y);
        if (!bearing_of(camera_, f.u, f.v, &f.bearing_cam)) continue;
        f.id = make_feature_id(camera_index_, next_id_++);
        f.score = k.response;
        ++per_cell[cell];
        --room;
        if (r > 0) cv::circle(occupancy_, p, r, cv::Scalar(255), cv::FILLED);
        new_indices->push_back(static_cast<int>(live->size()));
        live->push_back(f);
        ++out->counts.detected;
      }
    }
  }
  for (int cell : search) cell_count_after_scan_[cell] = per_cell[cell];
}

void Tracker::describe(const cv::Mat& image, std::vector<Feature>* live, const std::vector<int>& which) {
  if (!orb_ || which.empty()) return;
  auto store = [live](const std::vector<cv::KeyPoint>& kps, const cv::Mat& desc) {
    for (std::size_t i = 0; i < kps.size(); ++i) {  // ORB may drop keypoints too close to the border
      Feature& f = (*live)[kps[i].class_id];
      std::copy_n(desc.ptr<std::uint8_t>(static_cast<int>(i)), 32, f.descriptor.begin());
      f.has_descriptor = true;
      f.descriptor_age = 0;
    }
  };
  auto keypoint = [&](int k, cv::Point2f offset) {
    cv::KeyPoint kp(cv::Point2f((*live)[k].u, (*live)[k].v) - offset, static_cast<float>(config_.orb_patch_size));
    kp.octave = 0;
    kp.class_id = k;
    return kp;
  };
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  // ORB blurs its whole input: for a few keypoints, describe each in a crop
  // that holds its patch, the blur support and ORB's own border (the same
  // descriptor as from the whole image: tests/tracking).
  const int half = config_.orb_patch_size + 8;
  const double crop_area = (2.0 * half + 1) * (2.0 * half + 1);
  if (which.size() * crop_area < 0.25 * image.total()) {
    const cv::Rect full(0, 0, image.cols, image.rows);
    for (int k : which) {
      const int x = static_cast<int>(std::lround((*live)[k].u)), y = static_cast<int>(std::lround((*live)[k].v));
      const cv::Rect crop = cv::Rect(x - half, y - half, 2 * half + 1, 2 * half + 1) & full;
      kps.assign(1, keypoint(k, cv::Point2f(static_cast<float>(crop.x), static_cast<float>(crop.y))));
      orb_->compute(image(crop), kps, desc);
      store(kps, desc);
    }
    return;
  }
  for (int k : which) kps.push_back(keypoint(k, cv::Point2f(0, 0)));
  orb_->compute(image, kps, desc);
  store(kps, desc);
}

float Tracker::flow_gap_scale(TimeNs stamp_ns) {
  // Intervals within kFlowGapRatio of each other (the jitter of a steady
  // rate) keep the displacements as they are; beyond kFlowGapMax intervals
  // constant velocity in the image means little.
  constexpr double kFlowGapRatio = 0.25, kFlowGapMax = 3.0;
  const TimeNs interval = have_previous_ ? stamp_ns - prev_stamp_ns_ : 0;
  float scale = 1.0f;
  if (interval > 0 && prev_interval_ns_ > 0) {
    const double r = static_cast<double>(interval) / static_cast<double>(prev_interval_ns_);
    if (r > kFlowGapMax)
      scale = 0.0f;
    else if (std::abs(r - 1.0) > kFlowGapRatio)
      scale = static_cast<float>(r);
  }
  prev_interval_ns_ = interval > 0 ? interval : 0;
  prev_stamp_ns_ = stamp_ns;
  return scale;
}

Result<TrackerFrame> Tracker::process(const cv::Mat& gray, TimeNs stamp_ns,
                                      std::optional<std::uint32_t> quota) {
  if (auto s = check_image(gray); !s) return s.error().context(fmt::format("camera {}", camera_index_));
  const double t_start = now_ms(clock_);
  TrackerFrame out;
  out.stamp_ns = stamp_ns;
  out.camera_index = camera_index_;
  out.width = gray.cols;
  out.height = gray.rows;
  out.quota = quota ? *quota : static_cast<std::uint32_t>(config_.default_quota);

  double t0 = now_ms(clock_);
  // Reuses the buffers of two frames ago (no fresh pages every frame).
  std::vector<cv::Mat>& pyr = pyramid_;
  build_pyramid(gray, &pyr);
  static const std::vector<cv::Mat> kNoPrevious;
  const std::vector<cv::Mat>& prev_pyr = !have_previous_             ? kNoPrevious
                                         : config_.gain_compensation ? photometric_reference(pyr, &out)
                                                                     : prev_pyramid_;
  out.timings.pyramid_ms = now_ms(clock_) - t0;

  if (occupancy_.size() != gray.size()) occupancy_.create(gray.size(), CV_8UC1);
  occupancy_.setTo(0);
  std::vector<Feature> live;
  track(prev_pyr, pyr, flow_gap_scale(stamp_ns), &out, &live);

  t0 = now_ms(clock_);
  std::vector<int> fresh;
  detect(level_image(pyr), &live, &out, &fresh);
  out.timings.detect_ms = now_ms(clock_) - t0;

  t0 = now_ms(clock_);
  if (config_.orb_refresh_frames > 0) {
    for (std::size_t k = 0; k < live.size(); ++k)
      if (live[k].age > 0 && static_cast<int>(live[k].descriptor_age) >= config_.orb_refresh_frames)
        fresh.push_back(static_cast<int>(k));
  }
  describe(level_image(pyr), &live, fresh);
  out.timings.orb_ms = now_ms(clock_) - t0;

  if (config_.anchor_refinement) {
    t0 = now_ms(clock_);
    update_anchors(level_image(pyr), live);
    out.timings.anchor_ms += now_ms(clock_) - t0;
  }

  t0 = now_ms(clock_);
  out.num_candidates = static_cast<std::uint32_t>(live.size());
  for (int k : select_spread(live, gray.cols, gray.rows, config_.cell_size_px, out.quota))
    out.features.push_back(live[k]);
  out.timings.select_ms = now_ms(clock_) - t0;

  live_ = std::move(live);
  std::swap(prev_pyramid_, pyramid_);
  have_previous_ = true;
  out.timings.total_ms = now_ms(clock_) - t_start;
  return out;
}

}  // namespace omnislam::tracking
