// SPDX-License-Identifier: GPL-3.0-or-later
// Content-addressed image files: temp + fsync + rename + directory fsync, so a crash leaves
// either no file or the complete file under its hash (plus, at worst, a temporary to collect).
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>
#include <utility>

#include "engine/core/errors.h"
#include "engine/store/content_hash.h"
#include "engine/store/image_files_impl.h"

namespace waymark::store {
namespace {

constexpr const char* kTemporaryPrefix = ".tmp-";

[[noreturn]] void ThrowFileError(const std::string& what, const std::filesystem::path& path,
                                 int error_number) {
  throw EnvironmentError(EnvironmentKind::kFileSystem,
                         what + " '" + path.string() + "': " + std::strerror(error_number) +
                             (error_number == ENOSPC ? " (the disk is full; free space and "
                                                       "retry)"
                                                     : ""));
}

class FileDescriptor {
 public:
  explicit FileDescriptor(int fd) : fd_(fd) {}
  FileDescriptor(const FileDescriptor&) = delete;
  FileDescriptor& operator=(const FileDescriptor&) = delete;
  ~FileDescriptor() {
    if (fd_ >= 0) ::close(fd_);
  }
  int get() const { return fd_; }
  int Release() { return std::exchange(fd_, -1); }

 private:
  int fd_;
};

}  // namespace

void SyncPath(const std::filesystem::path& path, bool is_directory) {
  FileDescriptor fd(::open(path.c_str(), (is_directory ? O_DIRECTORY : 0) | O_RDONLY | O_CLOEXEC));
  if (fd.get() < 0) ThrowFileError("cannot open for fsync", path, errno);
  if (::fsync(fd.get()) != 0) ThrowFileError("fsync failed for", path, errno);
}

ImageDirectory::ImageDirectory(std::filesystem::path directory)
    : directory_(std::move(directory)) {}

void ImageDirectory::EnsureExists() const {
  if (std::filesystem::is_directory(directory_)) return;
  if (::mkdir(directory_.c_str(), 0755) != 0 && errno != EEXIST) {
    ThrowFileError("cannot create the image directory", directory_, errno);
  }
  SyncPath(directory_.parent_path().empty() ? "." : directory_.parent_path(), true);
}

std::string ImageDirectory::Write(std::span<const std::uint8_t> bytes) const {
  const std::string hash = Sha256Hex(bytes);
  const std::filesystem::path final_path = FileOf(hash);
  if (std::filesystem::exists(final_path)) return hash;
  EnsureExists();
  static std::atomic<std::uint64_t> counter{0};
  const std::filesystem::path temporary =
      directory_ / (std::string(kTemporaryPrefix) + hash + "-" + std::to_string(::getpid()) + "-" +
                    std::to_string(counter++));
  {
    FileDescriptor fd(::open(temporary.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644));
    if (fd.get() < 0) ThrowFileError("cannot create image file", temporary, errno);
    std::size_t written = 0;
    while (written < bytes.size()) {
      const ssize_t n = ::write(fd.get(), bytes.data() + written, bytes.size() - written);
      if (n < 0) {
        if (errno == EINTR) continue;
        const int error_number = errno;
        ::unlink(temporary.c_str());
        ThrowFileError("cannot write image file", temporary, error_number);
      }
      written += static_cast<std::size_t>(n);
    }
    if (::fsync(fd.get()) != 0) {
      const int error_number = errno;
      ::unlink(temporary.c_str());
      ThrowFileError("fsync failed for image file", temporary, error_number);
    }
    if (::close(fd.Release()) != 0) {
      const int error_number = errno;
      ::unlink(temporary.c_str());
      ThrowFileError("cannot close image file", temporary, error_number);
    }
  }
  if (::rename(temporary.c_str(), final_path.c_str()) != 0) {
    const int error_number = errno;
    ::unlink(temporary.c_str());
    ThrowFileError("cannot rename image file to", final_path, error_number);
  }
  SyncPath(directory_, true);
  return hash;
}

std::vector<std::uint8_t> ImageDirectory::Read(const std::string& hash) const {
  const std::filesystem::path file = FileOf(hash);
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    throw EnvironmentError(EnvironmentKind::kFileSystem,
                           "image file '" + file.string() +
                               "' is missing or unreadable; restore the image directory from a "
                               "backup");
  }
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                  std::istreambuf_iterator<char>());
  if (Sha256Hex(bytes) != hash) {
    throw EnvironmentError(EnvironmentKind::kFileSystem,
                           "image file '" + file.string() +
                               "' is damaged: its content does not match its name (SHA-256)");
  }
  return bytes;
}

bool ImageDirectory::IsIntact(const std::string& hash) const {
  try {
    Read(hash);
    return true;
  } catch (const EnvironmentError&) {
    return false;
  }
}

std::vector<std::string> ImageDirectory::List() const {
  std::vector<std::string> names;
  std::error_code error;
  if (!std::filesystem::is_directory(directory_, error)) return names;
  for (const auto& entry : std::filesystem::directory_iterator(directory_)) {
    if (entry.is_regular_file()) names.push_back(entry.path().filename().string());
  }
  return names;
}

bool ImageDirectory::IsTemporaryName(const std::string& name) {
  return name.rfind(kTemporaryPrefix, 0) == 0;
}

}  // namespace waymark::store
