#include "dem/io.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <stdexcept>

namespace meniscus::io
{
void write_file_atomically(const std::string &path, const std::string &content)
{
  namespace fs = std::filesystem;
  const fs::path target(path);
  std::error_code ec;
  if (target.has_parent_path())
    fs::create_directories(target.parent_path(), ec);
  const fs::path tmp = target.string() + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream os(tmp, std::ios::binary | std::ios::trunc);
    if (!os)
      throw std::runtime_error("cannot write '" + tmp.string() + "' (is the output directory writable?)");
    os.write(content.data(), static_cast<std::streamsize>(content.size()));
    os.flush();
    if (!os)
      {
        os.close();
        fs::remove(tmp, ec);
        throw std::runtime_error("writing '" + path + "' failed (disk full?); the previous file is intact");
      }
  }
  fs::rename(tmp, target, ec);
  if (ec)
    {
      fs::remove(tmp, ec);
      throw std::runtime_error("cannot rename the temporary file onto '" + path + "': " + ec.message());
    }
}

CsvSeries::CsvSeries(std::string path, std::vector<std::string> columns)
  : path_(std::move(path)), columns_(std::move(columns))
{
  body_ << std::setprecision(10);
}

void CsvSeries::add_row(const std::vector<double> &values)
{
  for (std::size_t k = 0; k < values.size(); ++k)
    body_ << (k ? "," : "") << values[k];
  body_ << '\n';
  ++n_rows_;
}

void CsvSeries::flush() const
{
  if (path_.empty())
    return;
  std::string header;
  for (std::size_t k = 0; k < columns_.size(); ++k)
    header += (k ? "," : "") + columns_[k];
  write_file_atomically(path_, header + "\n" + body_.str());
}

std::string Json::quote(const std::string &s)
{
  std::string out = "\"";
  for (char c : s)
    switch (c)
      {
        case '"': out += "\\\""; break;
        case '\\': out += "\\\\"; break;
        case '\n': out += "\\n"; break;
        case '\t': out += "\\t"; break;
        default:
          if (static_cast<unsigned char>(c) < 0x20)
            {
              char buf[8];
              std::snprintf(buf, sizeof buf, "\\u%04x", c);
              out += buf;
            }
          else
            out += c;
      }
  return out + "\"";
}

std::string Json::number(double v)
{
  if (!std::isfinite(v))
    return "null"; // JSON has no NaN; null says "not available"
  std::ostringstream os;
  os << std::setprecision(12) << v;
  return os.str();
}

Json &Json::set(const std::string &key, double value) { return set_raw(key, number(value)); }
Json &Json::set(const std::string &key, long value) { return set_raw(key, std::to_string(value)); }
Json &Json::set(const std::string &key, const std::string &value) { return set_raw(key, quote(value)); }
Json &Json::set(const std::string &key, bool value) { return set_raw(key, value ? "true" : "false"); }
Json &Json::set(const std::string &key, const Json &object) { return set_raw(key, object.str()); }
Json &Json::set(const std::string &key, const std::vector<Json> &array)
{
  std::string s = "[";
  for (std::size_t k = 0; k < array.size(); ++k)
    s += (k ? ", " : "") + array[k].str();
  return set_raw(key, s + "]");
}
Json &Json::set(const std::string &key, const std::vector<double> &array)
{
  std::string s = "[";
  for (std::size_t k = 0; k < array.size(); ++k)
    s += (k ? ", " : "") + number(array[k]);
  return set_raw(key, s + "]");
}
Json &Json::set_raw(const std::string &key, const std::string &raw_json)
{
  for (auto &e : entries_)
    if (e.first == key)
      {
        e.second = raw_json;
        return *this;
      }
  entries_.emplace_back(key, raw_json);
  return *this;
}

std::string Json::str(int indent) const
{
  const std::string pad(indent + 2, ' ');
  std::string s = "{";
  for (std::size_t k = 0; k < entries_.size(); ++k)
    s += (k ? ",\n" : "\n") + pad + quote(entries_[k].first) + ": " + entries_[k].second;
  return s + "\n" + std::string(indent, ' ') + "}";
}

namespace
{
double now_s()
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
} // namespace

Progress::Progress(std::string label, bool enabled)
  : label_(std::move(label)), enabled_(enabled), tty_(::isatty(2)), t0_(now_s())
{}

void Progress::update(double fraction, const std::string &extra)
{
  if (!enabled_)
    return;
  const double t = now_s();
  if (t - last_print_ < (tty_ ? 0.5 : 10.0))
    return;
  last_print_ = t;
  const double elapsed = t - t0_;
  const double eta     = fraction > 1e-6 ? elapsed * (1.0 - fraction) / fraction : 0.0;
  char buf[256];
  std::snprintf(buf, sizeof buf, "%s %5.1f %%  elapsed %.0f s  ETA %.0f s  %s", label_.c_str(),
                100.0 * fraction, elapsed, eta, extra.c_str());
  if (tty_)
    std::cerr << '\r' << buf << "\033[K" << std::flush;
  else
    std::cerr << buf << '\n';
}

void Progress::finish()
{
  if (enabled_ && tty_ && last_print_ > -1e29)
    std::cerr << '\n';
}
} // namespace meniscus::io
