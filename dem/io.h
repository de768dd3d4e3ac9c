// Small output helpers shared by every scene: atomic files, CSV time series, JSON summaries.
// std only, so that dem/ stays usable on its own.
#pragma once

#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace meniscus::io
{
/// Writes `content` to `path` through a temporary file in the same directory and a rename, so
/// a crash or a full disk never leaves a truncated file under the final name and never damages
/// an earlier result. Throws std::runtime_error naming the path on failure.
void write_file_atomically(const std::string &path, const std::string &content);

/// CSV time series: a header line of "name [unit]" columns, then rows; kept in memory and
/// written atomically by flush() (called periodically by long runs, and at the end).
class CsvSeries
{
public:
  CsvSeries() = default;
  CsvSeries(std::string path, std::vector<std::string> columns);
  void add_row(const std::vector<double> &values);
  void flush() const;
  std::size_t n_rows() const { return n_rows_; }

private:
  std::string              path_;
  std::vector<std::string> columns_;
  std::ostringstream       body_;
  std::size_t              n_rows_ = 0;
};

/// Minimal JSON object builder (ordered keys, nested objects and arrays as raw JSON).
class Json
{
public:
  Json &set(const std::string &key, double value);
  Json &set(const std::string &key, long value);
  Json &set(const std::string &key, int value) { return set(key, static_cast<long>(value)); }
  Json &set(const std::string &key, const std::string &value);
  Json &set(const std::string &key, const char *value) { return set(key, std::string(value)); }
  Json &set(const std::string &key, bool value);
  Json &set(const std::string &key, const Json &object);
  Json &set(const std::string &key, const std::vector<Json> &array);
  Json &set(const std::string &key, const std::vector<double> &array);
  Json &set_raw(const std::string &key, const std::string &raw_json);
  std::string str(int indent = 0) const;

  static std::string quote(const std::string &s);
  static std::string number(double v);

private:
  std::vector<std::pair<std::string, std::string>> entries_;
};

/// Progress line on long runs: in place on a terminal, plain lines every ~10 s otherwise.
class Progress
{
public:
  explicit Progress(std::string label, bool enabled = true);
  void update(double fraction, const std::string &extra = "");
  void finish();

private:
  std::string label_;
  bool        enabled_, tty_;
  double      t0_, last_print_ = -1e30;
};
} // namespace meniscus::io

namespace meniscus::dem
{
using io::write_file_atomically;
}
