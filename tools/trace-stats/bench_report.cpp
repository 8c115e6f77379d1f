// omnislam-bench-report: the table and the combined JSON of tools/bench-pipeline
// (docs/bench-pipeline.md) from the pieces one run wrote: the
// omnislam-trace-stats JSON of each mode, the launcher's --usage-json of
// each launch, the omnislam-tracker-reference JSON and the
// omnislam-bench-transport table. Prints the goals of issue [K] met or not.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

using nlohmann::json;

namespace {

bool read_json(const std::string& path, json& out, std::string& error) {
  if (path.empty()) return true;
  std::ifstream f(path);
  if (!f) {
    error = path + ": cannot read";
    return false;
  }
  try {
    out = json::parse(f);
  } catch (const std::exception& e) {
    error = path + ": not JSON: " + e.what();
    return false;
  }
  return true;
}

std::string trim(std::string s) {
  const auto a = s.find_first_not_of(" \t");
  const auto b = s.find_last_not_of(" \t\r\n");
  return a == std::string::npos ? "" : s.substr(a, b - a + 1);
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string part; std::getline(ss, part, sep);) out.push_back(trim(part));
  return out;
}

// Rows of omnislam-bench-transport's table:
// "profile size | p50 p99 | MB/s | ddsperf p50/p99, MB/s | ratio p50, MB/s".
json parse_transport(const std::string& path) {
  json rows = json::array();
  std::ifstream f(path);
  for (std::string line; std::getline(f, line);) {
    const auto cols = split(line, '|');
    if (cols.size() != 5 || cols[0].rfind("profile", 0) == 0) continue;
    json r;
    std::istringstream head(cols[0]);
    std::string profile, size_num, size_unit;
    head >> profile >> size_num >> size_unit;
    r["profile"] = profile;
    r["size"] = trim(size_num + " " + size_unit);
    double p50 = -1, p99 = -1, mbps = -1;
    std::sscanf(cols[1].c_str(), "%lf %lf", &p50, &p99);
    std::sscanf(cols[2].c_str(), "%lf", &mbps);
    r["rtt_p50_us"] = p50;
    r["rtt_p99_us"] = p99;
    r["throughput_mb_per_s"] = mbps;
    double rp50 = -1, rp99 = -1, rmbps = -1;
    if (std::sscanf(cols[3].c_str(), "%lf/%lf, %lf", &rp50, &rp99, &rmbps) == 3) {
      r["ddsperf_rtt_p50_us"] = rp50;
      r["ddsperf_rtt_p99_us"] = rp99;
      r["ddsperf_throughput_mb_per_s"] = rmbps;
    } else {
      r["ddsperf"] = cols[3];
    }
    double a = -1, b = -1;
    if (std::sscanf(cols[4].c_str(), "%lfx, %lfx", &a, &b) == 2) {
      r["ratio_rtt_p50"] = a;
      r["ratio_throughput"] = b;
    }
    rows.push_back(r);
  }
  return rows;
}

double num(const json& j, const char* key, double fallback = 0) {
  return j.contains(key) && j[key].is_number() ? j[key].get<double>() : fallback;
}

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string lat(const json& s) {  // "p50 / p90 / p99 / max" [ms]
  if (!s.is_object() || num(s, "n") == 0) return "-";
  return fmt("%.1f", num(s, "p50_ms")) + " / " + fmt("%.1f", num(s, "p90_ms")) + " / " + fmt("%.1f", num(s, "p99_ms")) +
         " / " + fmt("%.1f", num(s, "max_ms"));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"omnislam-bench-report: table and combined JSON of a tools/bench-pipeline run"};
  std::string lockstep_trace, lockstep_usage, live_trace, live_usage, tracker_ref, transport_text, json_path;
  std::string lockstep_warm, live_warm, lockstep_ate, live_ate;
  std::vector<std::string> params;
  app.add_option("--lockstep-trace", lockstep_trace, "omnislam-trace-stats JSON of the lockstep run");
  app.add_option("--lockstep-usage", lockstep_usage, "omnislam-launch --usage-json of the lockstep run");
  app.add_option("--lockstep-trace-warm", lockstep_warm, "omnislam-trace-stats --warmup N JSON of the lockstep run");
  app.add_option("--live-trace", live_trace, "omnislam-trace-stats JSON of the live run");
  app.add_option("--live-trace-warm", live_warm, "omnislam-trace-stats --warmup N JSON of the live run");
  app.add_option("--live-usage", live_usage, "omnislam-launch --usage-json of the live run");
  app.add_option("--tracker-ref", tracker_ref, "omnislam-tracker-reference JSON");
  app.add_option("--lockstep-ate", lockstep_ate, "omnislam-evaluate ape --json of the lockstep poses");
  app.add_option("--live-ate", live_ate, "omnislam-evaluate ape --json of the live poses");
  app.add_option("--transport-text", transport_text, "omnislam-bench-transport output");
  app.add_option("--param", params, "key=value recorded with the results (repeatable)");
  app.add_option("--json", json_path, "write the combined JSON here");
  CLI11_PARSE(app, argc, argv);

  json all;
  all["params"] = json::object();
  for (const auto& p : params) {
    const auto eq = p.find('=');
    if (eq == std::string::npos) {
      std::cerr << "omnislam-bench-report: --param '" << p << "': expected key=value\n";
      return 2;
    }
    all["params"][p.substr(0, eq)] = p.substr(eq + 1);
  }
  std::string error;
  json lt, lu, vt, vu, tr, lw, vw, la, va;
  if (!read_json(lockstep_warm, lw, error) || !read_json(live_warm, vw, error) || !read_json(lockstep_ate, la, error) ||
      !read_json(live_ate, va, error) ||
      !read_json(lockstep_trace, lt, error) || !read_json(lockstep_usage, lu, error) ||
      !read_json(live_trace, vt, error) || !read_json(live_usage, vu, error) || !read_json(tracker_ref, tr, error)) {
    std::cerr << "omnislam-bench-report: " << error << "\n";
    return 1;
  }
  if (!lt.is_null()) all["lockstep"] = {{"trace", lt}, {"usage", lu}};
  if (!vt.is_null()) all["live"] = {{"trace", vt}, {"usage", vu}};
  // ATE: the figures only (the per-pose errors stay in <mode>-ate.json).
  auto ate_summary = [](const json& a) {
    if (!a.is_object() || !a.contains("stats") || !a.contains("alignment")) return json();
    json s = {{"rmse_m", a["stats"].value("rmse", 0.0)},
              {"max_m", a["stats"].value("max", 0.0)},
              {"poses", a["stats"].value("count", 0)},
              {"align", a["alignment"].value("mode", std::string("?"))}};
    return s;
  };
  if (!la.is_null() && !lt.is_null() && !ate_summary(la).is_null()) all["lockstep"]["ate"] = ate_summary(la);
  if (!va.is_null() && !vt.is_null() && !ate_summary(va).is_null()) all["live"]["ate"] = ate_summary(va);
  if (!lw.is_null()) all["lockstep"]["trace_after_warmup"] = lw;
  if (!vw.is_null()) all["live"]["trace_after_warmup"] = vw;
  if (!tr.is_null()) all["tracker_reference"] = tr;
  if (!transport_text.empty()) all["transport_reference"] = parse_transport(transport_text);

  const json& P = all["params"];
  auto param = [&](const char* k) { return P.contains(k) ? P[k].get<std::string>() : std::string("?"); };
  std::printf("\n== bench-pipeline: %s x%s, %s cameras %s, %s Hz, %s s (%s frames), %s, commit %s\n",
              param("preset").c_str(), param("scale").c_str(), param("cameras").c_str(), param("image").c_str(),
              param("camera_rate_hz").c_str(), param("duration_s").c_str(), param("frames").c_str(),
              param("dds").c_str(), param("commit").c_str());
  std::printf("   machine: %s, %s cores, load average (1/5/15 min) %s at start, %s at end\n", param("host").c_str(),
              param("cores").c_str(), param("loadavg_start").c_str(), param("loadavg_end").c_str());
  std::printf("   tracker settings: lockstep %s, live %s\n\n", param("tracker_lockstep").c_str(),
              param("tracker_live").c_str());

  std::printf("%-9s %6s %6s %9s %9s | %-34s | %s\n", "mode", "frames", "poses", "rate_hz", "source_hz",
              "publish->pose p50/p90/p99/max ms", "per stage p50 / p99 ms");
  auto mode_row = [&](const char* name, const json& t) {
    if (t.is_null()) return;
    std::string stages;
    for (const auto& [k, s] : t["stages"].items()) {
      if (num(s, "n") == 0) continue;
      stages += (stages.empty() ? "" : ", ") + k + " " + fmt("%.1f", num(s, "p50_ms")) + "/" + fmt("%.1f", num(s, "p99_ms"));
    }
    std::printf("%-9s %6.0f %6.0f %9.2f %9.2f | %-34s | %s\n", name, num(t, "frames_published"),
                num(t, "poses_delivered"), num(t, "sustained_hz"), num(t, "publish_hz"), lat(t["end_to_end"]).c_str(),
                stages.c_str());
  };
  const std::string warm_tag =
      "  >=" + std::to_string(lw.is_null() ? (vw.is_null() ? 0 : vw.value("warmup_frames", 0)) : lw.value("warmup_frames", 0));
  mode_row("lockstep", lt);
  if (!lw.is_null()) mode_row(warm_tag.c_str(), lw);
  mode_row("live", vt);
  if (!vw.is_null()) mode_row(warm_tag.c_str(), vw);
  if (!lw.is_null() || !vw.is_null())
    std::printf("(rows '%s': latency without frame_seq below that (start-up); counts and rate as the row above)\n",
                warm_tag.c_str() + 2);
  if (!lt.is_null()) std::printf("lockstep between frames (pose k -> publish k+1): %s ms\n", lat(lt["between_frames"]).c_str());
  if (!lt.is_null()) std::printf("lockstep publish spread (first -> last camera's image): %s ms\n", lat(lt["publish_spread"]).c_str());
  if (!vt.is_null()) std::printf("live publish spread (first -> last camera's image): %s ms\n", lat(vt["publish_spread"]).c_str());
  for (const auto& [name, t] : {std::pair<const char*, const json*>{"lockstep", &lt}, {"live", &vt}}) {
    if (t->is_null()) continue;
    std::string cams;
    for (const auto& c : (*t)["cameras"])
      cams += "  cam" + std::to_string(c["camera"].get<int>()) + " " + std::to_string(c["feature_sets"].get<int>()) +
              " sets, " + fmt("%.1f", num(c["tracker"], "p50_ms")) + "/" + fmt("%.1f", num(c["tracker"], "p99_ms"));
    if (!cams.empty()) std::printf("%s trackers (image publish -> features p50/p99 ms):%s\n", name, cams.c_str());
  }
  // Where the high percentiles come from: the slowest frames by end-to-end latency.
  for (const auto& [name, t] : {std::pair<const char*, const json*>{"lockstep", &lt}, {"live", &vt}}) {
    if (t->is_null() || !t->contains("frames")) continue;
    std::vector<const json*> rows;
    for (const auto& f : (*t)["frames"])
      if (f.contains("end_to_end_ns") && f["end_to_end_ns"].is_number()) rows.push_back(&f);
    std::sort(rows.begin(), rows.end(), [](const json* a, const json* b) {
      return (*a)["end_to_end_ns"].get<std::int64_t>() > (*b)["end_to_end_ns"].get<std::int64_t>();
    });
    std::string worst;
    for (std::size_t i = 0; i < rows.size() && i < 4; ++i) {
      const json& f = *rows[i];
      auto ms_of = [&](const char* key) {
        return f.contains(key) && f[key].is_number() ? fmt("%.0f", f[key].get<double>() * 1e-6) : std::string("-");
      };
      worst += std::string(i ? ", " : " ") + "#" + std::to_string(f["frame_seq"].get<std::uint64_t>()) + " " +
               ms_of("end_to_end_ns") + " (tracker " + ms_of("tracker_ns") + ", cam " +
               std::to_string(f.value("slowest_camera", -1)) + ")";
    }
    if (!worst.empty()) std::printf("%s slowest frames (frame_seq, publish->pose ms):%s\n", name, worst.c_str());
  }

  for (const auto& [name, key] : {std::pair<const char*, const char*>{"lockstep", "lockstep"}, {"live", "live"}}) {
    if (!all.contains(key) || !all[key].contains("ate")) continue;
    const json& a = all[key]["ate"];
    std::printf("%s ATE vs ground truth: rmse %.3f m, max %.3f m over %d poses (align %s)\n", name,
                a["rmse_m"].get<double>(), a["max_m"].get<double>(), a["poses"].get<int>(),
                a["align"].get<std::string>().c_str());
  }

  // Per service.
  std::map<std::string, std::pair<json, json>> services;  // name -> (lockstep, live)
  std::vector<std::string> order;
  for (const auto& [u, live] : {std::pair<const json*, bool>{&lu, false}, {&vu, true}}) {
    if (u->is_null()) continue;
    for (const auto& s : (*u)["services"]) {
      const std::string n = s["name"];
      if (!services.count(n)) order.push_back(n);
      (live ? services[n].second : services[n].first) = s;
    }
  }
  if (!order.empty()) {
    std::printf("\n%-20s | %-22s | %-22s\n", "service", "lockstep cpu_s  rss_mib", "live cpu_s  rss_mib");
    auto cell = [](const json& s) {
      if (s.is_null()) return std::string("-");
      return fmt("%8.2f", num(s, "cpu_s")) + "  " + fmt("%7.1f", num(s, "peak_rss_mib"));
    };
    for (const auto& n : order) {
      const auto& [a, b] = services[n];
      std::printf("%-20s | %-22s | %-22s\n", n.c_str(), cell(a).c_str(), cell(b).c_str());
    }
    auto total = [](const json& u) {
      if (u.is_null()) return std::string("-");
      return fmt("%8.2f", num(u["total"], "cpu_s")) + "  " + fmt("%7.1f", num(u["total"], "peak_rss_mib_sum"));
    };
    std::printf("%-20s | %-22s | %-22s\n", "total (rss: sum)", total(lu).c_str(), total(vu).c_str());
    auto per_frame = [&](const json& u, const json& t) {
      if (u.is_null() || t.is_null() || num(t, "poses_delivered") == 0) return std::string("-");
      return fmt("%.0f ms", 1000 * num(u["total"], "cpu_s") / num(t, "frames_published"));
    };
    std::printf("%-20s | %-22s | %-22s\n", "cpu per frame", per_frame(lu, lt).c_str(), per_frame(vu, vt).c_str());
    try {
      const double cores = std::stod(param("cores")), rate = std::stod(param("camera_rate_hz"));
      std::printf("(CPU available per frame at the capture rate: %s cores / %s Hz = %.0f ms)\n", param("cores").c_str(),
                  param("camera_rate_hz").c_str(), 1000 * cores / rate);
      all["cpu_budget_per_frame_ms"] = 1000 * cores / rate;
    } catch (const std::exception&) {
    }
  }

  // References.
  std::printf("\nreferences (same run)\n");
  if (!tr.is_null())
    std::printf("  tracker camera 0 (%dx%d, one thread): ours %.2f ms, plain OpenCV pyramid+FAST+KLT %.2f ms: %.2fx "
                "(KLT %.2fx)\n",
                tr["width"].get<int>(), tr["height"].get<int>(), num(tr, "ours_total_p50_ms"),
                num(tr, "reference_total_p50_ms"), num(tr, "ratio_total"), num(tr, "ratio_klt"));
  else
    std::printf("  tracker: not measured\n");
  if (all.contains("transport_reference") && !all["transport_reference"].empty()) {
    for (const auto& r : all["transport_reference"]) {
      if (r.contains("ratio_rtt_p50"))
        std::printf("  transport %s %s: rtt p50 %.0f us vs ddsperf %.0f us (%.2fx), %.0f vs %.0f MB/s (%.2fx)\n",
                    r["profile"].get<std::string>().c_str(), r["size"].get<std::string>().c_str(), num(r, "rtt_p50_us"),
                    num(r, "ddsperf_rtt_p50_us"), num(r, "ratio_rtt_p50"), num(r, "throughput_mb_per_s"),
                    num(r, "ddsperf_throughput_mb_per_s"), num(r, "ratio_throughput"));
      else
        std::printf("  transport %s %s: rtt p50 %.0f us, %.0f MB/s; ddsperf: %s\n", r["profile"].get<std::string>().c_str(),
                    r["size"].get<std::string>().c_str(), num(r, "rtt_p50_us"), num(r, "throughput_mb_per_s"),
                    r.value("ddsperf", std::string("-")).c_str());
    }
  } else {
    std::printf("  transport: not measured\n");
  }

  // Goals of issue [K] (interim / goal).
  json goals = json::array();
  auto goal = [&](const std::string& what, bool measured, bool met, const std::string& value) {
    goals.push_back({{"goal", what}, {"measured", measured}, {"met", measured && met}, {"value", value}});
  };
  if (!lt.is_null()) {
    const double hz = num(lt, "sustained_hz");
    goal("lockstep >= 6 Hz", true, hz >= 6, fmt("%.2f Hz", hz));
    goal("lockstep >= 20 Hz", true, hz >= 20, fmt("%.2f Hz", hz));
    if (param("preset") == "theta_dual") goal("theta_dual lockstep >= 60 Hz", true, hz >= 60, fmt("%.2f Hz", hz));
  }
  if (!vt.is_null()) {
    const double f = num(vt, "frames_published"), p = num(vt, "poses_delivered");
    const double p99 = num(vt["end_to_end"], "p99_ms");
    const bool has = num(vt["end_to_end"], "n") > 0;
    goal("live: every frame posed", true, p >= f && f > 0, fmt("%.0f", p) + " of " + fmt("%.0f", f));
    if (P.contains("camera_rate_hz") && P.contains("speed")) {
      double want = 0;
      try {
        want = std::stod(P["camera_rate_hz"].get<std::string>()) * std::stod(P["speed"].get<std::string>());
      } catch (const std::exception&) {
      }
      const double got = num(vt, "publish_hz");
      goal("live: the source kept the capture rate (within 5 %)", got > 0, got >= 0.95 * want,
           fmt("%.2f", got) + " of " + fmt("%.2f Hz", want));
    }
    std::string warm;
    if (!vw.is_null())
      warm = " (" + fmt("%.1f ms", num(vw["end_to_end"], "p99_ms")) + " from frame " +
             std::to_string(vw.value("warmup_frames", 0)) + ")";
    goal("live p99 <= 100 ms", has, p99 <= 100, fmt("%.1f ms", p99) + warm);
    goal("live p99 <= 50 ms", has, p99 <= 50, fmt("%.1f ms", p99) + warm);
  }
  for (const auto& u : {&lu, &vu}) {
    if (u->is_null()) continue;
    const double rss = num((*u)["total"], "peak_rss_mib_sum");
    goal(std::string(u == &lu ? "lockstep" : "live") + ": all services <= 1 GiB RSS (sum of peaks)", true, rss <= 1024,
         fmt("%.0f MiB", rss));
  }
  all["goals"] = goals;
  if (!goals.empty()) {
    std::printf("\ngoals (issue [K])\n");
    for (const auto& g : goals)
      std::printf("  %-4s %-48s %s\n", !g["measured"].get<bool>() ? "n/a" : g["met"].get<bool>() ? "MET" : "NO",
                  g["goal"].get<std::string>().c_str(), g["value"].get<std::string>().c_str());
  }
  if (!json_path.empty()) {
    std::ofstream f(json_path);
    f << all.dump(2) << "\n";
    if (!f) {
      std::cerr << "omnislam-bench-report: cannot write " << json_path << "\n";
      return 1;
    }
  }
  return 0;
}
