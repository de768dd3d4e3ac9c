#include "fem/atomic_file.h"

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <unistd.h>

namespace meniscus::fem
{
void commit_file(const std::string &temporary, const std::string &path)
{
  std::error_code ec;
  std::filesystem::rename(temporary, path, ec);
  if (ec)
    {
      // Leave nothing behind: the previous file at `path` is untouched by a failed rename.
      std::error_code ignored;
      std::filesystem::remove(temporary, ignored);
      throw std::runtime_error("cannot rename " + temporary + " to " + path + ": " + ec.message());
    }
}

void write_file_atomically(const std::string &path, const std::string &content)
{
  // The pid keeps two processes writing the same file from sharing a temporary.
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary);
    out << content;
    out.flush();
    if (!out)
      {
        out.close();
        std::error_code ignored;
        std::filesystem::remove(tmp, ignored);
        throw std::runtime_error("cannot write " + tmp + " (disk full or not writable?); " + path + " is intact");
      }
  }
  commit_file(tmp, path);
}
} // namespace meniscus::fem
