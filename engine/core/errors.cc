// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/core/errors.h"

#include <string>
#include <utility>

namespace waymark {
namespace {

// Only the file name: full build paths make messages long and machine-specific.
std::string_view BaseName(std::string_view path) {
  const auto slash = path.find_last_of('/');
  return slash == std::string_view::npos ? path : path.substr(slash + 1);
}

std::string Location(const std::source_location& where) {
  std::string text(BaseName(where.file_name()));
  text += ':';
  text += std::to_string(where.line());
  return text;
}

}  // namespace

BadInput::BadInput(const std::string& message, std::string where)
    : std::invalid_argument(message), where_(std::move(where)) {}

void ThrowBadInput(std::string_view message, std::source_location where) {
  throw BadInput(std::string(message), Location(where));
}

void ThrowInvalidArgument(std::string_view message, std::source_location where) {
  std::string text = Location(where);
  text += ": ";
  text += message;
  throw std::invalid_argument(text);
}

std::string_view ToString(EnvironmentKind kind) {
  switch (kind) {
    case EnvironmentKind::kCamera:
      return "camera";
    case EnvironmentKind::kRobot:
      return "robot";
    case EnvironmentKind::kDatabase:
      return "database";
    case EnvironmentKind::kFileSystem:
      return "file system";
    case EnvironmentKind::kOther:
      break;
  }
  return "environment";
}

EnvironmentError::EnvironmentError(EnvironmentKind kind, const std::string& message)
    : std::runtime_error(message), kind_(kind) {}

}  // namespace waymark
