// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Grey image files: the one place that reads and writes the engine's 8-bit images (capture
// directories, `waymark-cli markers detect`, `sim capture`). Through OpenCV's imgcodecs, so any
// format it reads works; colour images are converted to grey.

#include <filesystem>

#include "engine/camera/frame_pair.h"

namespace waymark {

// Reads `file` as an 8-bit grey image. Throws BadInput (engine/core/errors.h) naming the file
// when it is missing ("F: image file missing") or not an image ("F: not a readable image").
Image8 LoadGreyImage(const std::filesystem::path& file);

// Writes `image` to `file` in the format its extension names (.png, ...). Throws BadInput for
// an extension no encoder knows, EnvironmentError (kFileSystem) when the file cannot be written.
void SaveGreyImage(const std::filesystem::path& file, const Image8& image);

struct ImageFileSize {
  int width = 0;
  int height = 0;
};
// The size of an image file, read from the PNG header (IHDR) without decoding the pixels; other
// formats are decoded. Throws BadInput naming the file when it is missing or not an image.
ImageFileSize ReadImageFileSize(const std::filesystem::path& file);

}  // namespace waymark
