// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Error types of the engine (DESIGN.md, "Errors"):
//  - invalid arguments from code throw std::invalid_argument whose message carries file:line;
//  - environment failures (camera lost, robot link down, database locked, disk full) throw
//    EnvironmentError with a kind, caught at the app edge and shown to the user;
//  - expected failures (too few views, marker not seen) are results with a status, not throws.

#include <source_location>
#include <stdexcept>
#include <string>
#include <string_view>

namespace waymark {

// Bad input from a person or a file (an option, a scenario, plate, capture or calibration file):
// what() is the plain message for the person ("capture.json: views[3].right: missing"); the
// source location is kept apart, for the log. Derives from std::invalid_argument, so every
// handler of bad input catches it.
class BadInput : public std::invalid_argument {
 public:
  BadInput(const std::string& message, std::string where);
  const std::string& where() const noexcept { return where_; }  // "file.cc:123"

 private:
  std::string where_;
};

// Throws BadInput(message) remembering where it was thrown.
[[noreturn]] void ThrowBadInput(std::string_view message,
                                std::source_location where = std::source_location::current());

// A violated precondition (a programming error): throws std::invalid_argument("file.cc:123:
// message"), the location in the message because it is meant for the log.
[[noreturn]] void ThrowInvalidArgument(
    std::string_view message, std::source_location where = std::source_location::current());

// Throws like ThrowInvalidArgument when `condition` is false.
inline void Require(bool condition, std::string_view message,
                    std::source_location where = std::source_location::current()) {
  if (!condition) ThrowInvalidArgument(message, where);
}

// What part of the outside world failed.
enum class EnvironmentKind {
  kCamera,      // camera pair lost, timeout, bad frame
  kRobot,       // robot link down, protective stop, refused command
  kDatabase,    // database locked, corrupt, newer schema
  kFileSystem,  // missing directory, read-only file, disk full
  kOther,
};

std::string_view ToString(EnvironmentKind kind);

// A failure of something outside the program. what() is a full plain-language message.
class EnvironmentError : public std::runtime_error {
 public:
  EnvironmentError(EnvironmentKind kind, const std::string& message);
  EnvironmentKind kind() const noexcept { return kind_; }

 private:
  EnvironmentKind kind_;
};

// Thrown by CancellationToken::ThrowIfCancelled(); long work unwinds with it and leaves no
// partial result behind.
class Cancelled : public std::runtime_error {
 public:
  Cancelled() : std::runtime_error("the operation was cancelled") {}
};

}  // namespace waymark
