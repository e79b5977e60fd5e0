#pragma once
// Small text and file helpers shared by the marker file readers (markers.csv, TRC, C3D); not a
// public interface.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace mocap::io::internal {

// The whole file; InputError naming the path when it cannot be opened or read.
std::string ReadWholeFile(const std::string& path);
// Writes `bytes` to path; RuntimeFailure naming the path when it cannot.
void WriteWholeFile(const std::string& path, std::string_view bytes);

// Walks text line by line ('\n', a trailing '\r' dropped), counting lines from 1.
class LineReader {
 public:
  explicit LineReader(std::string_view text) : text_(text) {}
  // False at the end of the text.
  bool Next(std::string_view* line);
  int line_number() const { return line_; }
  // True when the line just returned had no '\n' after it (the text's last line).
  bool last_line_unterminated() const { return unterminated_; }

 private:
  std::string_view text_;
  size_t pos_ = 0;
  int line_ = 0;
  bool unterminated_ = false;
};

// Fields between separators ("a,,b" gives three; "" gives one empty field).
std::vector<std::string_view> Split(std::string_view line, char separator);
// The whole field as a finite number / an integer; false if it is anything else (also empty).
bool ParseDouble(std::string_view field, double* value);
bool ParseInt64(std::string_view field, int64_t* value);
// The field without leading and trailing spaces and tabs.
std::string_view Trim(std::string_view field);
// "file:line: "
std::string Where(const std::string& name, int line);
// Text for a message: at most 40 characters, non-printable bytes as '?'.
std::string Quote(std::string_view field);

}  // namespace mocap::io::internal
