// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/camera/image_io.h"

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "engine/core/errors.h"

namespace waymark {

Image8 LoadGreyImage(const std::filesystem::path& file) {
  if (!std::filesystem::exists(file)) ThrowBadInput(file.string() + ": image file missing");
  const cv::Mat mat = cv::imread(file.string(), cv::IMREAD_GRAYSCALE);
  if (mat.empty()) ThrowBadInput(file.string() + ": not a readable image");
  Image8 image(mat.cols, mat.rows);
  for (int y = 0; y < mat.rows; ++y) {
    const std::uint8_t* row = mat.ptr<std::uint8_t>(y);
    std::copy(row, row + mat.cols,
              image.pixels.begin() + static_cast<std::ptrdiff_t>(y) * mat.cols);
  }
  return image;
}

void SaveGreyImage(const std::filesystem::path& file, const Image8& image) {
  Require(!image.empty() && image.pixels.size() == static_cast<std::size_t>(image.width) *
                                                       static_cast<std::size_t>(image.height),
          "SaveGreyImage: the image is empty or its pixel count is not width x height");
  const cv::Mat mat(image.height, image.width, CV_8UC1,
                    const_cast<std::uint8_t*>(image.pixels.data()));
  if (!cv::haveImageWriter(file.string())) {
    ThrowBadInput(file.string() + ": no image format for the extension '" +
                  file.extension().string() + "' (use .png)");
  }
  if (!cv::imwrite(file.string(), mat)) {
    throw EnvironmentError(EnvironmentKind::kFileSystem, "cannot write " + file.string());
  }
}

ImageFileSize ReadImageFileSize(const std::filesystem::path& file) {
  if (!std::filesystem::exists(file)) ThrowBadInput(file.string() + ": image file missing");
  // PNG: 8-byte signature, then the IHDR chunk (length, "IHDR", width, height big-endian).
  unsigned char header[24] = {};
  std::ifstream in(file, std::ios::binary);
  in.read(reinterpret_cast<char*>(header), sizeof(header));
  static const unsigned char kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (in.gcount() == sizeof(header) && std::equal(kPng, kPng + 8, header) &&
      std::equal(header + 12, header + 16, "IHDR")) {
    const auto be32 = [&](int at) {
      return static_cast<int>((std::uint32_t{header[at]} << 24) |
                              (std::uint32_t{header[at + 1]} << 16) |
                              (std::uint32_t{header[at + 2]} << 8) | std::uint32_t{header[at + 3]});
    };
    return {be32(16), be32(20)};
  }
  const cv::Mat mat = cv::imread(file.string(), cv::IMREAD_GRAYSCALE);
  if (mat.empty()) ThrowBadInput(file.string() + ": not a readable image");
  return {mat.cols, mat.rows};
}

}  // namespace waymark
