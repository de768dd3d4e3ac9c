// Files appear complete or not at all: written under a temporary name, then renamed.
#pragma once
#include <string>

namespace meniscus::fem
{
void write_file_atomically(const std::string &path, const std::string &content);
/// Renames `temporary` to `path` (both in the same directory), throwing on failure.
void commit_file(const std::string &temporary, const std::string &path);
} // namespace meniscus::fem
