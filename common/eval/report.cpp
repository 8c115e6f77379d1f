#include "common/eval/report.hpp"

#include <fstream>
#include <iomanip>
#include <sstream>

namespace omnislam::eval {
namespace {

std::string align_title(const Evaluation& e) {
  switch (e.config.align) {
    case AlignMode::none: return "not aligned";
    case AlignMode::se3: return "SE(3) Umeyama alignment";
    case AlignMode::sim3: return "Sim(3) Umeyama alignment";
    case AlignMode::origin: return "origin alignment (first pose)";
  }
  return "";
}

}  // namespace

std::string title(const Evaluation& e) {
  std::ostringstream out;
  out << (e.config.metric == Metric::ape ? "APE" : "RPE") << " w.r.t. "
      << (e.config.relation == PoseRelation::translation ? "translation" : "rotation angle") << " ("
      << e.unit() << ")";
  if (e.config.metric == Metric::rpe) {
    out << ", delta " << e.config.rpe.delta << " " << to_string(e.config.rpe.delta_unit)
        << (e.config.rpe.all_pairs ? " (all pairs)" : " (consecutive pairs)");
  }
  out << ", " << align_title(e);
  if (e.config.align != AlignMode::none && e.config.n_to_align > 0)
    out << " on the first " << e.config.n_to_align << " poses";
  return out.str();
}

std::string format_table(const Evaluation& e) {
  std::ostringstream out;
  out << title(e) << "\n";
  auto dropped = [](std::size_t n) {
    return n == 0 ? std::string() : ", " + std::to_string(n) + " repeated stamps dropped";
  };
  auto damaged = [](const std::vector<std::string>& w) {
    return w.empty() ? std::string()
                     : "; READ WITH " + std::to_string(w.size()) + " WARNING" + (w.size() == 1 ? "" : "S") +
                           ": only what could be read is evaluated, first: " + w.front();
  };
  out << "  reference  " << e.ref_name << " (" << e.ref_poses << " poses" << dropped(e.ref_dropped_duplicates)
      << damaged(e.ref_warnings) << ")\n";
  out << "  estimate   " << e.est_name << " (" << e.est_poses << " poses" << dropped(e.est_dropped_duplicates)
      << damaged(e.est_warnings) << ")\n";
  out << "  matched    " << e.association.size() << " of " << e.association.max_possible << " possible";
  if (e.association.by_time) {
    out << " (by time, t_max_diff " << e.config.association.t_max_diff_s << " s, t_offset "
        << e.config.association.t_offset_s << " s)\n";
  } else {
    out << " (by index)\n";
  }
  if (e.config.metric == Metric::rpe) {
    out << "  pairs      " << e.rpe_index_pairs.size() << " (chosen on the "
        << (e.config.rpe.pairs_from_reference ? "reference" : "estimate") << ")\n";
  }
  if (e.config.align != AlignMode::none) {
    out << std::setprecision(9) << "  scale      " << e.alignment.scale << "\n";
  }
  out << std::fixed << std::setprecision(6);
  const std::pair<const char*, double> rows[] = {
      {"rmse", e.stats.rmse}, {"mean", e.stats.mean}, {"median", e.stats.median}, {"std", e.stats.std},
      {"min", e.stats.min},   {"max", e.stats.max},   {"sse", e.stats.sse}};
  for (const auto& [name, value] : rows) out << "  " << std::setw(9) << name << "  " << value << "\n";
  return out.str();
}

nlohmann::json to_json(const Evaluation& e) {
  using nlohmann::json;
  json j;
  j["title"] = title(e);
  j["metric"] = to_string(e.config.metric);
  j["pose_relation"] = to_string(e.config.relation);
  j["unit"] = e.unit();
  j["reference"] = {{"file", e.ref_name},
                    {"poses", e.ref_poses},
                    {"dropped_duplicates", e.ref_dropped_duplicates},
                    {"warnings", e.ref_warnings}};
  j["estimate"] = {{"file", e.est_name},
                   {"poses", e.est_poses},
                   {"dropped_duplicates", e.est_dropped_duplicates},
                   {"warnings", e.est_warnings}};
  j["association"] = {{"by_time", e.association.by_time},
                      {"matched", e.association.size()},
                      {"max_possible", e.association.max_possible},
                      {"t_max_diff_s", e.config.association.t_max_diff_s},
                      {"t_offset_s", e.config.association.t_offset_s}};
  json rotation = json::array();
  for (int r = 0; r < 3; ++r)
    rotation.push_back({e.alignment.R_ref_est(r, 0), e.alignment.R_ref_est(r, 1), e.alignment.R_ref_est(r, 2)});
  j["alignment"] = {{"mode", to_string(e.config.align)},
                    {"n_to_align", e.config.n_to_align},
                    {"scale", e.alignment.scale},
                    {"R_ref_est", rotation},
                    {"t_ref_est", {e.alignment.t_ref_est.x(), e.alignment.t_ref_est.y(), e.alignment.t_ref_est.z()}}};
  if (e.config.metric == Metric::rpe) {
    json pairs = json::array();
    for (const auto& [a, b] : e.rpe_index_pairs) pairs.push_back({a, b});
    j["rpe"] = {{"delta", e.config.rpe.delta},
                {"delta_unit", to_string(e.config.rpe.delta_unit)},
                {"all_pairs", e.config.rpe.all_pairs},
                {"rel_delta_tol", e.config.rpe.rel_delta_tol},
                {"pairs_from_reference", e.config.rpe.pairs_from_reference},
                {"index_pairs", pairs}};
  }
  j["stats"] = {{"count", e.stats.count}, {"rmse", e.stats.rmse}, {"mean", e.stats.mean},
                {"median", e.stats.median}, {"std", e.stats.std}, {"min", e.stats.min},
                {"max", e.stats.max}, {"sse", e.stats.sse}};
  j["errors"] = e.errors;
  j["seconds_from_start"] = e.seconds_from_start;
  j["distances_from_start"] = e.distances_from_start;
  return j;
}

Status write_json(const Evaluation& evaluation, const std::string& path) {
  std::ofstream out(path);
  if (!out) return fail(path + ": cannot open for writing");
  out << std::setw(2) << to_json(evaluation) << "\n";
  out.close();
  if (!out) return fail(path + ": write failed");
  return ok_status();
}

}  // namespace omnislam::eval
