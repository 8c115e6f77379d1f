#include "common/calib/image_folder.hpp"

#include <algorithm>
#include <filesystem>

#include <fmt/format.h>

#include "common/image/decode_gray.hpp"

namespace omnislam::calib {

Result<FolderViews> detect_folder(const std::string& dir, const BoardSpec& board,
                                  const DetectOptions& options,
                                  const std::function<void(const std::string&)>& progress) {
  namespace fs = std::filesystem;
  if (Status s = board.validate(); !s) return s.error();
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return fail(fmt::format("{}: not a folder", dir));
  FolderViews out;
  std::vector<fs::path> paths;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    if (e.is_regular_file() && (ext == ".png" || ext == ".jpg" || ext == ".jpeg"))
      paths.push_back(e.path());
  }
  if (ec) return fail(fmt::format("{}: cannot list: {}", dir, ec.message()));
  if (paths.empty()) return fail(fmt::format("{}: no .png/.jpg/.jpeg images", dir));
  std::sort(paths.begin(), paths.end());
  out.input.board = board;
  for (size_t i = 0; i < paths.size(); ++i) {
    const std::string file = paths[i].filename().string();
    auto img = image::read_gray_file(paths[i].string());
    if (!img) return img.error();
    if (i == 0) {
      out.input.width = img->cols;
      out.input.height = img->rows;
      out.first_image = *img;
    } else if (img->cols != out.input.width || img->rows != out.input.height) {
      return fail(fmt::format("{}: image is {}x{}, but {} is {}x{}: all images of a camera must "
                              "have one size",
                              paths[i].string(), img->cols, img->rows, paths[0].filename().string(),
                              out.input.width, out.input.height));
    }
    out.files.push_back(file);
    const BoardDetection d = detect_board(*img, board, options);
    if (d.found) out.input.views.push_back({file, d.corners_px});
    else out.rejected.emplace_back(file, d.reason);
    if (progress)
      progress(fmt::format("[{}/{}] {}: {}", i + 1, paths.size(), file,
                           d.found ? fmt::format("board found (edges {:.2f} px)", d.edge_width_px)
                                   : d.reason));
  }
  if (out.input.views.empty()) {
    std::string why;
    for (size_t i = 0; i < out.rejected.size() && i < 5; ++i)
      why += fmt::format("; {}: {}", out.rejected[i].first, out.rejected[i].second);
    if (out.rejected.size() > 5) why += fmt::format("; ... ({} more)", out.rejected.size() - 5);
    return fail(fmt::format("{}: no board ({}) found in any of the {} images{}", dir,
                            board.describe(), paths.size(), why));
  }
  return out;
}

}  // namespace omnislam::calib
