#include "common/dataset/files.hpp"

#include <cerrno>
#include <charconv>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace omnislam::dataset::detail {

namespace {
// A folder opens as a stream and its first read throws (libstdc++:
// basic_filebuf::underflow, "Is a directory"); a device such as /dev/zero
// never ends. A data.csv line naming either made the readers abort or hang
// (fuzzing, docs/robustness.md "Fuzzing"): only regular files are read.
Status check_regular(const std::string& path) {
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (!ec && std::filesystem::exists(st) && !std::filesystem::is_regular_file(st))
    return fail(path + (std::filesystem::is_directory(st) ? ": is a folder" : ": not a regular file (a device or a pipe?)") +
                "; not read");
  return {};
}
}  // namespace

Result<std::vector<std::uint8_t>> read_bytes(const std::string& path) {
  if (auto s = check_regular(path); !s) return s.error();
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail(path + ": cannot open: " + std::strerror(errno));
  try {
    std::vector<std::uint8_t> b((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (in.bad()) return fail(path + ": read error");
    return b;
  } catch (const std::ios_base::failure& e) {
    return fail(path + ": read error: " + e.what());
  }
}

Result<std::string> read_text(const std::string& path) {
  if (auto s = check_regular(path); !s) return s.error();
  std::ifstream in(path);
  if (!in) return fail(path + ": cannot open: " + std::strerror(errno));
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

Status write_bytes(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return fail(path + ": cannot create: " + std::strerror(errno));
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!out) return fail(path + ": write failed");
  return {};
}

namespace {
std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}
}  // namespace

Result<std::vector<CsvLine>> read_csv(const std::string& path) {
  if (auto s = check_regular(path); !s) return s.error();
  std::ifstream in(path);
  if (!in) return fail(path + ": cannot open: " + std::strerror(errno));
  std::vector<CsvLine> out;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    CsvLine c;
    c.line = n;
    std::stringstream ss(t);
    std::string f;
    while (std::getline(ss, f, ',')) c.fields.push_back(trim(f));
    out.push_back(std::move(c));
  }
  return out;
}

bool parse_int64(const std::string& s, std::int64_t& v) {
  const char* e = s.data() + s.size();
  auto r = std::from_chars(s.data(), e, v);
  return r.ec == std::errc() && r.ptr == e && !s.empty();
}

}  // namespace omnislam::dataset::detail
