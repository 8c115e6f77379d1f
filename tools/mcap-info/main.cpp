// omnislam-mcap-info: what an MCAP file holds — topics, types, message
// counts, duration, rates, chunk compression — from the summary, or by
// scanning the records when there is none (truncated / killed recording,
// with the reader's warning). --verify scans every record and checks every
// CRC even when a summary is present.
#include <cstdio>
#include <map>

#include <CLI/CLI.hpp>

#include "common/core/cli.hpp"

#include "common/mcap/reader.hpp"

using namespace omnislam;

int main(int argc, char** argv) {
  std::string path;
  bool verify = false, quiet_warnings = false;
  CLI::App app{"omnislam-mcap-info: summary of an MCAP file (works on truncated files)"};
  app.add_option("file", path, "MCAP file")->required();
  app.add_flag("--verify", verify, "read every record and check every CRC (ignores the summary)");
  app.add_flag("--no-warnings", quiet_warnings, "do not print the reader's warnings");
  if (auto rc = omnislam::cli::parse(app, argc, argv)) return *rc;

  std::vector<std::string> warnings;
  mcap::ReaderOptions o;
  o.use_summary = !verify;
  o.on_warning = [&](const std::string& w) {
    warnings.push_back(w);
    if (!quiet_warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  };
  auto r = mcap::Reader::open(path, o);
  if (!r) {
    std::fprintf(stderr, "error: %s\n", r.message().c_str());
    return 2;
  }
  auto& rd = **r;
  struct TopicInfo {
    std::uint64_t count = 0, bytes = 0, first = 0, last = 0;
  };
  std::map<std::uint16_t, TopicInfo> info;
  std::uint64_t total = 0, t_first = 0, t_last = 0;
  std::uint32_t chunks = 0;
  std::map<std::string, std::uint64_t> compressions;
  const bool from_summary = rd.has_summary() && rd.statistics();
  if (from_summary) {
    const auto& st = *rd.statistics();
    total = st.message_count;
    t_first = st.message_start_time;
    t_last = st.message_end_time;
    chunks = st.chunk_count;
    for (const auto& [ch, n] : st.channel_message_counts) info[ch].count = n;
    for (const auto& ci : rd.chunk_indexes()) ++compressions[ci.compression.empty() ? "none" : ci.compression];
  } else {
    while (true) {
      auto m = rd.next();
      if (!m) {
        std::fprintf(stderr, "error: %s\n", m.message().c_str());
        return 2;
      }
      if (!*m) break;
      auto& ti = info[(*m)->channel_id];
      if (ti.count == 0) ti.first = (*m)->log_time;
      ++ti.count;
      ti.bytes += (*m)->data.size();
      ti.last = (*m)->log_time;
      if (total == 0 || (*m)->log_time < t_first) t_first = (*m)->log_time;
      t_last = std::max(t_last, (*m)->log_time);
      ++total;
    }
    compressions = rd.chunk_compressions();
    for (const auto& [c, n] : compressions) chunks += static_cast<std::uint32_t>(n);
  }
  const double duration = total ? (t_last - t_first) * 1e-9 : 0.0;
  std::printf("file:        %s (%llu bytes)\n", path.c_str(), static_cast<unsigned long long>(rd.file_size()));
  std::printf("library:     %s   profile: '%s'\n", rd.header().library.c_str(), rd.header().profile.c_str());
  std::printf("summary:     %s\n", from_summary ? "yes" : verify ? "not used (--verify: every record read)"
                                                                : "none (records scanned)");
  std::printf("messages:    %llu\n", static_cast<unsigned long long>(total));
  std::printf("start:       %.9f s\nend:         %.9f s\nduration:    %.3f s\n", t_first * 1e-9, t_last * 1e-9, duration);
  std::printf("chunks:      %u", chunks);
  for (const auto& [c, n] : compressions) std::printf("  %s: %llu", c.c_str(), static_cast<unsigned long long>(n));
  std::printf("\nschemas:     %zu   channels: %zu   metadata: %zu   attachments: %zu\n", rd.schemas().size(),
              rd.channels().size(), rd.metadata().size(), rd.attachments().size());
  std::printf("\n%-34s %-34s %10s %10s\n", "topic", "type (schema)", "messages", "rate [Hz]");
  for (const auto& [id, ch] : rd.channels()) {
    const auto it = info.find(id);
    const std::uint64_t n = it == info.end() ? 0 : it->second.count;
    std::string type = "-";
    if (auto s = rd.schemas().find(ch.schema_id); s != rd.schemas().end()) type = s->second.name + " (" + s->second.encoding + ")";
    const double rate = duration > 0 && n > 1 ? (n - 1) / duration : 0.0;
    std::printf("%-34s %-34s %10llu %10.2f\n", ch.topic.c_str(), type.c_str(), static_cast<unsigned long long>(n), rate);
  }
  if (!warnings.empty()) std::printf("\n%zu warning(s); see stderr\n", warnings.size());
  return 0;
}
