# omnislam::mcap — MCAP writer and reader (our own, per https://mcap.dev/spec),
# zstd / lz4 chunk compression, CRC32. No OpenCV, no DDS.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)

add_library(omnislam_mcap STATIC
  crc32.cpp
  records.cpp
  compression.cpp
  writer.cpp
  reader.cpp)
add_library(omnislam::mcap ALIAS omnislam_mcap)
target_include_directories(omnislam_mcap PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam_mcap PUBLIC omnislam::core PRIVATE PkgConfig::ZSTD PkgConfig::LZ4)
