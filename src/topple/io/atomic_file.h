#pragma once
// Every output file is written to a temporary name in the same folder and renamed into place, so a
// run killed at any moment never leaves a torn file (DESIGN.md "One run, one directory").
#include <string>
#include <initializer_list>
#include <string_view>

namespace topple::io {

/// Writes `content` to `path` atomically (temporary file + fsync + rename). Throws std::runtime_error.
void write_file_atomic(const std::string& path, std::string_view content);
/// The same, for content in several parts (written one after the other, never joined in memory).
void write_file_atomic(const std::string& path, std::initializer_list<std::string_view> parts);

/// Reads a whole file; throws std::runtime_error naming the file if it cannot.
std::string read_file(const std::string& path);

}  // namespace topple::io
