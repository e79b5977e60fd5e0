#include "io/marker_recording_text.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <iterator>
#include <sstream>

#include "core/error.h"

namespace mocap::io::internal {

std::string ReadWholeFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open");
  std::ostringstream bytes;
  bytes << in.rdbuf();
  if (in.bad()) throw InputError(path + ": read failed");
  return std::move(bytes).str();
}

void WriteWholeFile(const std::string& path, std::string_view bytes) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw RuntimeFailure(path + ": cannot write");
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) throw RuntimeFailure(path + ": write failed");
}

bool LineReader::Next(std::string_view* line) {
  if (pos_ >= text_.size()) return false;
  const size_t end = text_.find('\n', pos_);
  unterminated_ = end == std::string_view::npos;
  const size_t stop = unterminated_ ? text_.size() : end;
  *line = text_.substr(pos_, stop - pos_);
  if (!line->empty() && line->back() == '\r') line->remove_suffix(1);
  pos_ = unterminated_ ? text_.size() : end + 1;
  ++line_;
  return true;
}

std::vector<std::string_view> Split(std::string_view line, char separator) {
  std::vector<std::string_view> fields;
  size_t start = 0;
  while (true) {
    const size_t end = line.find(separator, start);
    if (end == std::string_view::npos) {
      fields.push_back(line.substr(start));
      return fields;
    }
    fields.push_back(line.substr(start, end - start));
    start = end + 1;
  }
}

bool ParseDouble(std::string_view field, double* value) {
  if (field.empty()) return false;
  const char* first = field.data();
  const char* last = field.data() + field.size();
  if (*first == '+') ++first;  // from_chars takes no '+', other writers print one
  if (first == last || (*first == '-' && field.front() == '+')) return false;
  const auto r = std::from_chars(first, last, *value);
  return r.ec == std::errc() && r.ptr == last && std::isfinite(*value);
}

bool ParseInt64(std::string_view field, int64_t* value) {
  if (field.empty()) return false;
  const auto r = std::from_chars(field.data(), field.data() + field.size(), *value);
  return r.ec == std::errc() && r.ptr == field.data() + field.size();
}

std::string_view Trim(std::string_view field) {
  const size_t first = field.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  const size_t last = field.find_last_not_of(" \t");
  return field.substr(first, last - first + 1);
}

std::string Where(const std::string& name, int line) {
  return name + ":" + std::to_string(line) + ": ";
}

std::string Quote(std::string_view field) {
  std::string out = "'";
  for (size_t i = 0; i < field.size() && i < 40; ++i) {
    const unsigned char c = static_cast<unsigned char>(field[i]);
    out += (c >= 0x20 && c < 0x7f) ? static_cast<char>(c) : '?';
  }
  if (field.size() > 40) out += "...";
  return out + "'";
}

}  // namespace mocap::io::internal
