// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Implementation detail of the SQLite store (no other module includes this): the directory of
// image files named by their SHA-256. A file appears under its final name only complete and
// durable: written to a temporary name, fsync'ed, renamed, and the directory fsync'ed.

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace waymark::store {

class ImageDirectory {
 public:
  explicit ImageDirectory(std::filesystem::path directory);

  const std::filesystem::path& path() const { return directory_; }
  std::filesystem::path FileOf(const std::string& hash) const { return directory_ / hash; }

  // Creates the directory (one level, its parent must exist) when missing.
  void EnsureExists() const;
  // Writes the bytes under their hash (no-op when the file already exists) and returns it.
  std::string Write(std::span<const std::uint8_t> bytes) const;
  // Reads and verifies the file; throws EnvironmentError(kFileSystem) when it is missing,
  // unreadable or its content does not match the hash.
  std::vector<std::uint8_t> Read(const std::string& hash) const;
  // True when the file exists and its content hashes to `hash`.
  bool IsIntact(const std::string& hash) const;
  // Names of all entries (final files and leftover temporaries).
  std::vector<std::string> List() const;

  static bool IsTemporaryName(const std::string& name);

 private:
  std::filesystem::path directory_;
};

// fsync of a file or directory by path; throws EnvironmentError(kFileSystem) on failure.
void SyncPath(const std::filesystem::path& path, bool is_directory);

}  // namespace waymark::store
