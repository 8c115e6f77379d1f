#include "fusion/budget/budget_manager.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <numeric>
#include <cstring>

#include <fmt/format.h>

namespace omnislam::budget {

std::vector<std::uint32_t> apportion(std::uint32_t total, const std::vector<double>& weights, std::uint32_t floor_each) {
  const std::size_t n = weights.size();
  std::vector<std::uint32_t> out(n, 0);
  if (n == 0) return out;
  if (static_cast<std::uint64_t>(floor_each) * n > total) {
    for (std::size_t i = 0; i < n; ++i) out[i] = total / n + (i < total % n ? 1 : 0);
    return out;
  }
  const std::uint32_t rest = total - floor_each * static_cast<std::uint32_t>(n);
  double sum = 0;
  for (double w : weights) sum += (std::isfinite(w) && w > 0) ? w : 0;
  std::vector<double> frac(n, 0);
  std::uint32_t given = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double w = (std::isfinite(weights[i]) && weights[i] > 0) ? weights[i] : 0;
    const double exact = sum > 0 ? rest * (w / sum) : static_cast<double>(rest) / n;
    const auto whole = static_cast<std::uint32_t>(std::floor(exact));
    out[i] = floor_each + whole;
    frac[i] = exact - whole;
    given += whole;
  }
  std::vector<std::size_t> idx(n);
  std::iota(idx.begin(), idx.end(), 0);
  std::stable_sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return frac[a] > frac[b]; });
  for (std::size_t k = 0; given < rest && k < n; ++k, ++given) ++out[idx[k]];
  return out;
}

namespace {

/// Monotone map of a float to an unsigned key that sorts larger floats first.
inline std::uint32_t desc_bits(float f) {
  std::uint32_t b;
  std::memcpy(&b, &f, sizeof b);
  const std::uint32_t asc = (b & 0x80000000u) ? ~b : (b | 0x80000000u);
  return ~asc;
}

Status check_cameras(const std::vector<Eigen::Isometry3d>& T_rig_cam) {
  if (T_rig_cam.empty() || static_cast<int>(T_rig_cam.size()) > kMaxCameras)
    return fail(fmt::format("rig: {} cameras, the budget manager handles 1..{}", T_rig_cam.size(), kMaxCameras));
  for (std::size_t c = 0; c < T_rig_cam.size(); ++c) {
    const Eigen::Matrix4d& M = T_rig_cam[c].matrix();
    if (!M.allFinite()) return fail(fmt::format("rig: camera {}: T_rig_cam is not finite", c));
    const Eigen::Matrix3d R = T_rig_cam[c].linear();
    if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-3)
      return fail(fmt::format("rig: camera {}: T_rig_cam rotation is not orthonormal", c));
  }
  return ok_status();
}

}  // namespace

BudgetManager::BudgetManager(const BudgetConfig& config)
    : config_(config),
      grid_(config.sphere_rows),
      index_(config.dedup_angle_rad),
      depth_index_(std::max(config.dedup_angle_rad, config.dedup_parallax_rad)),
      chord2_angle_(static_cast<float>(std::pow(2 * std::sin(config.dedup_angle_rad / 2), 2))),
      chord2_parallax_(static_cast<float>(std::pow(2 * std::sin(config.dedup_parallax_rad / 2), 2))) {
  cell_mask_.assign(grid_.num_cells(), 0);
  cell_seen_.assign(grid_.num_cells(), 0);
}

Result<BudgetManager> BudgetManager::create(const BudgetConfig& config, const std::vector<Eigen::Isometry3d>& T_rig_cam) {
  if (auto s = config.validate(); !s) return s.error();
  BudgetManager m(config);
  if (auto s = m.set_cameras(T_rig_cam); !s) return s.error();
  return m;
}

Status BudgetManager::set_cameras(const std::vector<Eigen::Isometry3d>& T_rig_cam) {
  if (auto s = check_cameras(T_rig_cam); !s) return s;
  const std::size_t kept = std::min(cameras_.size(), T_rig_cam.size());
  double kept_sum = 0;
  for (std::size_t c = 0; c < kept; ++c) kept_sum += cameras_[c].share;
  const double fresh = kept > 0 && kept_sum > 0 ? kept_sum / kept : 1.0;
  cameras_.resize(T_rig_cam.size());
  for (std::size_t c = 0; c < cameras_.size(); ++c) {
    cameras_[c].R_rig_cam = T_rig_cam[c].linear().cast<float>();
    cameras_[c].t_rig_cam = T_rig_cam[c].translation().cast<float>();
    if (c >= kept) cameras_[c].share = fresh;
  }
  double sum = 0;
  for (const auto& c : cameras_) sum += c.share;
  for (auto& c : cameras_) c.share = sum > 0 ? c.share / sum : 1.0 / cameras_.size();
  return ok_status();
}

void BudgetManager::add_feedback(const Feedback& feedback) {
  const double a = config_.inlier_smoothing;
  // Without per-camera residuals, the ids say it (upper 8 bits: camera index).
  std::vector<CameraFeedback> from_ids;
  if (feedback.cameras.empty() && (!feedback.inlier_ids.empty() || !feedback.outlier_ids.empty())) {
    from_ids.resize(cameras_.size());
    for (std::size_t c = 0; c < from_ids.size(); ++c) from_ids[c].camera = static_cast<int>(c);
    for (std::uint64_t id : feedback.inlier_ids)
      if (const std::size_t c = id >> 56; c < from_ids.size()) ++from_ids[c].inliers;
    for (std::uint64_t id : feedback.outlier_ids)
      if (const std::size_t c = id >> 56; c < from_ids.size()) ++from_ids[c].outliers;
  }
  for (const auto& f : feedback.cameras.empty() ? from_ids : feedback.cameras) {
    if (f.camera < 0 || f.camera >= num_cameras()) continue;
    const std::uint64_t n = std::uint64_t{f.inliers} + f.outliers;
    if (n == 0) continue;
    CameraState& c = cameras_[f.camera];
    const double ratio = static_cast<double>(f.inliers) / static_cast<double>(n);
    c.inlier_ratio = c.has_feedback ? (1 - a) * c.inlier_ratio + a * ratio : ratio;
    c.has_feedback = true;
  }
  inlier_ids_ = feedback.inlier_ids;
  outlier_ids_ = feedback.outlier_ids;
  std::sort(inlier_ids_.begin(), inlier_ids_.end());
  std::sort(outlier_ids_.begin(), outlier_ids_.end());
}

std::vector<double> BudgetManager::shares() const {
  std::vector<double> s;
  for (const auto& c : cameras_) s.push_back(c.share);
  return s;
}

std::vector<double> BudgetManager::inlier_ratios() const {
  std::vector<double> s;
  for (const auto& c : cameras_) s.push_back(c.inlier_ratio);
  return s;
}

float BudgetManager::utility(const Candidate& c) const {
  const BudgetConfig& k = config_;
  const float s = std::max(0.0f, std::isfinite(c.score) ? c.score : 0.0f);
  float u = static_cast<float>(k.weight_fast) * s / (s + static_cast<float>(k.fast_score_ref));
  u += static_cast<float>(k.score_age) * static_cast<float>(std::min<std::uint32_t>(c.age, k.age_full_frames)) /
       static_cast<float>(k.age_full_frames);
  if (c.depth_ok) {
    u += static_cast<float>(k.score_depth);
    if (c.range_m < k.near_range_m) u += static_cast<float>(k.score_near);
  }
  if (!inlier_ids_.empty() && std::binary_search(inlier_ids_.begin(), inlier_ids_.end(), c.id))
    u += static_cast<float>(k.score_inlier);
  if (!outlier_ids_.empty() && std::binary_search(outlier_ids_.begin(), outlier_ids_.end(), c.id))
    u -= static_cast<float>(k.score_outlier);
  return u;
}

bool BudgetManager::duplicate(const Item& a, const Item& b) const {
  if (a.camera == b.camera) return false;
  // Squared chords, not cosines: exact enough in float at 0.3 deg.
  const float chord2 = (a.b_rig - b.b_rig).squaredNorm();
  if (a.depth_ok && b.depth_ok) {
    if (chord2 >= chord2_parallax_ && chord2 >= chord2_angle_) return false;
    const float lim = std::max(static_cast<float>(config_.dedup_distance_m),
                               static_cast<float>(config_.dedup_distance_rel) * std::min(a.range, b.range));
    return (a.p_rig - b.p_rig).squaredNorm() < lim * lim;
  }
  return chord2 < chord2_angle_;
}

Selection BudgetManager::select(const std::vector<CameraCandidates>& frame) {
  const int N = num_cameras();
  const BudgetConfig& k = config_;
  Selection out;
  out.total_budget = static_cast<std::uint32_t>(k.total_budget);
  out.cameras.resize(N);

  // 1. Every candidate into the rig frame, its sphere cell and its score.
  items_.clear();
  std::vector<double> depth_frac(N, 0), age_mean(N, 0);
  for (int c = 0; c < N && c < static_cast<int>(frame.size()); ++c) {
    const CameraCandidates& f = frame[c];
    if (!f.present) continue;
    const CameraState& s = cameras_[c];
    int nd = 0;
    double age = 0;
    for (int i = 0; i < static_cast<int>(f.candidates.size()); ++i) {
      const Candidate& cand = f.candidates[i];
      Item it;
      it.b_rig = s.R_rig_cam * cand.bearing_cam;
      it.depth_ok = cand.depth_ok && std::isfinite(cand.range_m) && cand.range_m > 0;
      it.range = it.depth_ok ? cand.range_m : 0.0f;
      it.p_rig = it.depth_ok ? Eigen::Vector3f(s.t_rig_cam + it.b_rig * cand.range_m) : Eigen::Vector3f::Zero();
      it.utility = utility(cand);
      it.cell = grid_.cell(it.b_rig);
      it.camera = c;
      it.index = i;
      it.round = 0;
      items_.push_back(it);
      nd += it.depth_ok;
      age += static_cast<double>(std::min<std::uint32_t>(cand.age, k.age_full_frames)) / k.age_full_frames;
    }
    if (!f.candidates.empty()) {
      depth_frac[c] = static_cast<double>(nd) / f.candidates.size();
      age_mean[c] = age / f.candidates.size();
    }
  }
  const int M = static_cast<int>(items_.size());

  // 2. Coverage: which cameras occupy which cells.
  std::fill(cell_mask_.begin(), cell_mask_.end(), 0u);
  std::fill(cell_seen_.begin(), cell_seen_.end(), 0u);
  for (const Item& it : items_) cell_mask_[it.cell] |= 1u << it.camera;
  std::vector<double> occupied(N, 0), unique(N, 0);
  for (const Item& it : items_) {
    const std::uint32_t bit = 1u << it.camera;
    if (cell_seen_[it.cell] & bit) continue;
    cell_seen_[it.cell] |= bit;
    occupied[it.camera] += 1;
    unique[it.camera] += 1.0 / std::popcount(cell_mask_[it.cell]);
  }

  // 3. Raw weights -> smoothed shares.
  std::vector<double> raw(N, 0);
  double raw_sum = 0;
  for (int c = 0; c < N; ++c) {
    const CameraState& s = cameras_[c];
    const bool present = c < static_cast<int>(frame.size()) && frame[c].present && occupied[c] > 0;
    if (!present) continue;
    const std::uint32_t live = std::max<std::uint32_t>(frame[c].num_live, static_cast<std::uint32_t>(frame[c].candidates.size()));
    if (live < static_cast<std::uint32_t>(k.blind_candidates)) continue;
    if (s.has_feedback && s.inlier_ratio < k.blind_inlier_ratio) continue;
    const double texture = std::min(1.0, static_cast<double>(live) / k.full_texture_candidates);
    const double inl = k.weight_inlier > 0 ? std::pow(std::clamp(s.inlier_ratio, 0.0, 1.0), k.weight_inlier) : 1.0;
    const double cov = k.coverage_floor + (1 - k.coverage_floor) * unique[c] / occupied[c];
    raw[c] = texture * inl * (1 + k.weight_age * age_mean[c]) * (1 + k.weight_depth * depth_frac[c]) * cov;
    raw_sum += raw[c];
  }
  for (int c = 0; c < N; ++c) cameras_[c].blind_count = raw[c] > 0 ? 0 : cameras_[c].blind_count + 1;
  if (raw_sum > 0) {
    // Smoothed towards this frame's split; a camera blind for blind_frames
    // frames in a row drops to 0 at once.
    const double a = k.share_smoothing;
    double sum = 0;
    for (int c = 0; c < N; ++c) {
      CameraState& s = cameras_[c];
      s.share = s.blind_count >= k.blind_frames ? 0.0 : (1 - a) * s.share + a * raw[c] / raw_sum;
      sum += s.share;
    }
    for (auto& c : cameras_) c.share /= sum;
  }
  std::vector<double> share(N);
  for (int c = 0; c < N; ++c) share[c] = cameras_[c].share;

  // 4. Targets (the budget split over the cameras).
  const bool unlimited = k.total_budget == 0;
  const std::uint32_t B = static_cast<std::uint32_t>(k.total_budget);
  const std::uint32_t floor_q = unlimited ? 0 : std::min<std::uint32_t>(k.min_quota, B / N);
  std::vector<std::uint32_t> target = unlimited ? std::vector<std::uint32_t>(N, 0) : apportion(B, share, floor_q);

  // 5. Spread order: per camera, round r takes the r-th best of every sphere
  //    cell; all cameras merged by (round, score desc, camera, index). Items
  //    are grouped by (camera, cell) and by round with counting sorts; a
  //    round is sorted by score only when the greedy pass reaches it.
  const int C = grid_.num_cells();
  bucket_start_.assign(static_cast<std::size_t>(N) * C + 1, 0);
  for (const Item& it : items_) ++bucket_start_[it.camera * C + it.cell + 1];
  for (std::size_t b = 1; b < bucket_start_.size(); ++b) bucket_start_[b] += bucket_start_[b - 1];
  keys_.resize(M);
  {
    fill_.assign(bucket_start_.begin(), bucket_start_.end() - 1);
    for (int i = 0; i < M; ++i) keys_[fill_[items_[i].camera * C + items_[i].cell]++] = {desc_bits(items_[i].utility), static_cast<std::uint32_t>(i)};
  }
  std::uint32_t max_round = 0;
  for (std::size_t b = 0; b + 1 < bucket_start_.size(); ++b) {
    const int lo = bucket_start_[b], hi = bucket_start_[b + 1];
    if (hi - lo > 1) std::sort(keys_.begin() + lo, keys_.begin() + hi);
    for (int j = lo; j < hi; ++j) items_[keys_[j].item].round = static_cast<std::uint32_t>(j - lo);
    if (hi - lo > 0) max_round = std::max<std::uint32_t>(max_round, hi - lo - 1);
  }
  round_start_.assign(max_round + 2, 0);
  for (const Item& it : items_) ++round_start_[it.round + 1];
  for (std::size_t r = 1; r < round_start_.size(); ++r) round_start_[r] += round_start_[r - 1];
  fill_.assign(round_start_.begin(), round_start_.end() - 1);
  for (int i = 0; i < M; ++i) keys_[fill_[items_[i].round]++] = {desc_bits(items_[i].utility), static_cast<std::uint32_t>(i)};
  std::vector<bool> round_sorted(max_round + 1, false);

  // 6. Greedy over that order: a camera takes up to its target; a candidate
  //    that is another camera's already taken scene point is a duplicate.
  //    Then the spare budget goes to whatever is left, in the same order.
  state_.assign(M, 0);
  index_.clear();
  std::uint32_t taken_total = 0;
  depth_index_.clear();
  // Every taken item is in index_ (neighbourhood: dedup_angle_rad); taken
  // items with depth also in depth_index_ (dedup_parallax_rad), where only
  // an item with depth looks.
  auto is_dup = [&](const Item& it) {
    bool dup = false;
    index_.visit(it.b_rig, [&](int j) {
      if (!dup && duplicate(it, items_[j])) dup = true;
    });
    if (!dup && it.depth_ok)
      depth_index_.visit(it.b_rig, [&](int j) {
        if (!dup && duplicate(it, items_[j])) dup = true;
      });
    return dup;
  };
  auto pass = [&](bool respect_targets) {
    for (std::uint32_t r = 0; M > 0 && r <= max_round; ++r) {
      if (!unlimited && taken_total >= B) return;
      if (!round_sorted[r]) {
        std::sort(keys_.begin() + round_start_[r], keys_.begin() + round_start_[r + 1]);
        round_sorted[r] = true;
      }
      for (int j = round_start_[r]; j < round_start_[r + 1]; ++j) {
        if (!unlimited && taken_total >= B) return;
        const int o = static_cast<int>(keys_[j].item);
        if (state_[o] != 0) continue;
        Item& it = items_[o];
        CameraAllocation& a = out.cameras[it.camera];
        if (respect_targets && a.selected >= target[it.camera]) continue;
        if (is_dup(it)) {
          state_[o] = 2;
          ++a.duplicates;
          ++out.duplicates_removed;
          continue;
        }
        state_[o] = 1;
        ++a.selected;
        ++taken_total;
        index_.insert(it.b_rig, o);
        if (it.depth_ok) depth_index_.insert(it.b_rig, o);
      }
    }
  };
  pass(!unlimited);
  if (!unlimited && taken_total < B) pass(false);

  // 7. Quotas for the next frame: headroom over the target, at least the floor,
  //    the part above the floors scaled down so that they sum to <= B.
  for (int c = 0; c < N; ++c) {
    out.cameras[c].target = unlimited ? out.cameras[c].selected : target[c];
    out.cameras[c].weight = static_cast<float>(share[c]);
  }
  if (unlimited) {
    for (auto& a : out.cameras) a.quota = static_cast<std::uint32_t>(k.unlimited_quota);
  } else {
    std::vector<double> extra(N);
    double extra_sum = 0;
    for (int c = 0; c < N; ++c) {
      // A camera without a share (blind) gets the floor only.
      const double desired =
          share[c] > 0 ? std::max<double>(floor_q, std::ceil(k.quota_headroom * target[c])) : static_cast<double>(floor_q);
      extra[c] = desired - floor_q;
      extra_sum += extra[c];
    }
    const double room = static_cast<double>(B) - static_cast<double>(floor_q) * N;
    if (extra_sum <= room) {
      for (int c = 0; c < N; ++c) out.cameras[c].quota = floor_q + static_cast<std::uint32_t>(extra[c]);
    } else {
      const auto q = apportion(B, extra, floor_q);
      for (int c = 0; c < N; ++c) out.cameras[c].quota = q[c];
    }
  }

  // 8. The picks, by camera then candidate id.
  for (int i = 0; i < M; ++i)
    if (state_[i] == 1) out.picks.push_back({items_[i].camera, items_[i].index});
  std::sort(out.picks.begin(), out.picks.end(), [&](const Pick& a, const Pick& b) {
    if (a.camera != b.camera) return a.camera < b.camera;
    const auto ia = frame[a.camera].candidates[a.index].id, ib = frame[b.camera].candidates[b.index].id;
    if (ia != ib) return ia < ib;
    return a.index < b.index;
  });
  return out;
}

}  // namespace omnislam::budget
