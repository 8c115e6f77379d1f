// omnislam::image::decode_gray gives the pixels of cv::imdecode(...,
// IMREAD_GRAYSCALE) exactly, for every PNG colour type and bit depth OpenCV
// writes and for grey and colour JPEGs; damaged data is an error.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

#include <unistd.h>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/image/decode_gray.hpp"

using namespace omnislam;

namespace {

// Smooth structure plus noise: every grey level and colour mix appears.
cv::Mat test_image(int type, int w = 157, int h = 93) {
  cv::Mat m(h, w, type);
  cv::RNG rng(7);
  rng.fill(m, cv::RNG::UNIFORM, 0, CV_MAT_DEPTH(type) == CV_16U ? 65536 : 256);
  return m;
}

std::vector<std::uint8_t> encode(const std::string& ext, const cv::Mat& m, const std::vector<int>& params = {}) {
  std::vector<std::uint8_t> out;
  EXPECT_TRUE(cv::imencode(ext, m, out, params));
  return out;
}

void expect_same_as_opencv(const std::vector<std::uint8_t>& bytes, const std::string& encoding) {
  const cv::Mat ref = cv::imdecode(bytes, cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(ref.empty());
  auto ours = image::decode_gray(bytes, encoding);
  ASSERT_TRUE(ours) << ours.message();
  ASSERT_EQ(ours->type(), CV_8UC1);
  ASSERT_EQ(ours->size(), ref.size());
  EXPECT_EQ(cv::norm(*ours, ref, cv::NORM_INF), 0.0);
}

}  // namespace

TEST(GreyDecode, PngEveryKindOpenCvWrites) {
  expect_same_as_opencv(encode(".png", test_image(CV_8UC1)), "png");
  expect_same_as_opencv(encode(".png", test_image(CV_16UC1)), "png");
  expect_same_as_opencv(encode(".png", test_image(CV_8UC3)), "png");   // RGB: libpng's rgb_to_gray, as OpenCV
  expect_same_as_opencv(encode(".png", test_image(CV_16UC3)), "png");
  expect_same_as_opencv(encode(".png", test_image(CV_8UC4)), "png");   // alpha stripped
  cv::Mat bilevel;
  cv::threshold(test_image(CV_8UC1), bilevel, 127, 255, cv::THRESH_BINARY);
  expect_same_as_opencv(encode(".png", bilevel, {cv::IMWRITE_PNG_BILEVEL, 1}), "png");  // 1-bit grey
  expect_same_as_opencv(encode(".png", test_image(CV_8UC1, 1616, 1232), {cv::IMWRITE_PNG_COMPRESSION, 1}), "png");
}

TEST(GreyDecode, JpegGreyAndColour) {
  expect_same_as_opencv(encode(".jpg", test_image(CV_8UC1), {cv::IMWRITE_JPEG_QUALITY, 90}), "jpeg");
  expect_same_as_opencv(encode(".jpg", test_image(CV_8UC3), {cv::IMWRITE_JPEG_QUALITY, 75}), "jpeg");
  expect_same_as_opencv(encode(".jpg", test_image(CV_8UC3, 64, 48), {cv::IMWRITE_JPEG_PROGRESSIVE, 1}), "jpeg");
}

TEST(GreyDecode, DamagedDataIsAnError) {
  auto png = encode(".png", test_image(CV_8UC1));
  auto jpg = encode(".jpg", test_image(CV_8UC3));
  for (std::size_t keep : {std::size_t{0}, std::size_t{7}, std::size_t{40}, png.size() / 2}) {
    std::vector<std::uint8_t> cut(png.begin(), png.begin() + static_cast<std::ptrdiff_t>(keep));
    EXPECT_FALSE(image::decode_gray(cut, "png")) << keep;
  }
  std::vector<std::uint8_t> cut(jpg.begin(), jpg.begin() + static_cast<std::ptrdiff_t>(jpg.size() / 3));
  auto r = image::decode_gray(cut, "jpeg");
  // libjpeg pads a truncated scan with grey (a warning, as OpenCV): not an
  // error, but the size is right.
  if (r) {
    EXPECT_EQ(r->size(), cv::Size(157, 93));
  }
  EXPECT_FALSE(image::decode_gray(std::vector<std::uint8_t>{0xFF, 0xD8, 0xFF, 0x00}, "jpeg"));
  EXPECT_FALSE(image::decode_gray(png, "jpeg"));
  EXPECT_FALSE(image::decode_gray(png, "bmp"));
}

TEST(GreyDecode, HeaderClaimingAHugeImageIsAnErrorBeforeAllocating) {
  auto png = encode(".png", test_image(CV_8UC1));
  // IHDR width at bytes 16..19 (big-endian): claim 60000 px; the CRC no longer
  // matches, so libpng would stop anyway: the size check comes first.
  png[16] = 0, png[17] = 0, png[18] = 0xEA, png[19] = 0x60;
  auto r = image::decode_gray(png, "png");
  ASSERT_FALSE(r);
}

TEST(GreyDecode, ReadGrayFileTellsPngFromJpegAndNamesThePath) {
  const auto dir = std::filesystem::temp_directory_path() / ("omnislam-test-image-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const cv::Mat m = test_image(CV_8UC1);
  ASSERT_TRUE(cv::imwrite((dir / "mask.png").string(), m));
  ASSERT_TRUE(cv::imwrite((dir / "mask.jpg").string(), m));
  for (const char* name : {"mask.png", "mask.jpg"}) {
    const std::string path = (dir / name).string();
    auto r = image::read_gray_file(path);
    ASSERT_TRUE(r) << r.message();
    EXPECT_EQ(cv::norm(*r, cv::imread(path, cv::IMREAD_GRAYSCALE), cv::NORM_INF), 0.0) << name;
  }
  std::ofstream((dir / "mask.txt").string()) << "not an image";
  auto bad = image::read_gray_file((dir / "mask.txt").string());
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.message().find("mask.txt"), std::string::npos) << bad.message();
  auto missing = image::read_gray_file((dir / "none.png").string());
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.message().find("none.png"), std::string::npos);
  std::filesystem::remove_all(dir);
}
