// SPDX-License-Identifier: GPL-3.0-or-later
// Grey image files round-trip exactly; missing, corrupt and unwritable files are named.
#include "engine/camera/image_io.h"

#include <gtest/gtest.h>

#include <fstream>
#include <functional>

#include "engine/core/errors.h"

namespace waymark {
namespace {

std::filesystem::path FreshDirectory(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("waymark_image_io_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

std::string BadInputMessage(const std::function<void()>& f) {
  try {
    f();
  } catch (const BadInput& e) {
    return e.what();
  }
  return "";
}

TEST(ImageIo, PngRoundTripsEveryPixel) {
  const auto dir = FreshDirectory("round_trip");
  Image8 image(7, 5);  // odd sizes: no row padding assumed
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x)
      image.at(x, y) = static_cast<std::uint8_t>(37 * x + 11 * y);
  }
  SaveGreyImage(dir / "a.png", image);
  const Image8 back = LoadGreyImage(dir / "a.png");
  EXPECT_EQ(back.width, 7);
  EXPECT_EQ(back.height, 5);
  EXPECT_EQ(back.pixels, image.pixels);
}

TEST(ImageIo, FileSizeFromThePngHeaderAndFromOtherFormats) {
  const auto dir = FreshDirectory("size");
  SaveGreyImage(dir / "a.png", Image8(321, 123));
  SaveGreyImage(dir / "b.bmp", Image8(64, 48));  // no PNG header: decoded
  const ImageFileSize png = ReadImageFileSize(dir / "a.png");
  EXPECT_EQ(png.width, 321);
  EXPECT_EQ(png.height, 123);
  const ImageFileSize bmp = ReadImageFileSize(dir / "b.bmp");
  EXPECT_EQ(bmp.width, 64);
  EXPECT_EQ(bmp.height, 48);
  EXPECT_EQ(BadInputMessage([&] { ReadImageFileSize(dir / "none.png"); }),
            (dir / "none.png").string() + ": image file missing");
  std::ofstream(dir / "junk.png") << "not a png";
  EXPECT_EQ(BadInputMessage([&] { ReadImageFileSize(dir / "junk.png"); }),
            (dir / "junk.png").string() + ": not a readable image");
}

TEST(ImageIoBadInput, MissingCorruptAndUnwritableFilesAreNamed) {
  const auto dir = FreshDirectory("bad");
  const auto missing = dir / "missing.png";
  EXPECT_EQ(BadInputMessage([&] { LoadGreyImage(missing); }),
            missing.string() + ": image file missing");
  std::ofstream(dir / "junk.png") << "not a png";
  EXPECT_EQ(BadInputMessage([&] { LoadGreyImage(dir / "junk.png"); }),
            (dir / "junk.png").string() + ": not a readable image");
  EXPECT_NE(BadInputMessage([&] {
              SaveGreyImage(dir / "a.nosuchformat", Image8(4, 4));
            }).find("no image format for the extension '.nosuchformat'"),
            std::string::npos);
  EXPECT_THROW(SaveGreyImage(dir / "no" / "such" / "dir.png", Image8(4, 4)), EnvironmentError);
  EXPECT_THROW(SaveGreyImage(dir / "empty.png", Image8()), std::invalid_argument);
}

}  // namespace
}  // namespace waymark
