#include "text_reader.hpp"

#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include "tessera/common/error.hpp"

namespace tessera::mesh::detail {
namespace {

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

}  // namespace

std::string printable(std::string_view s) {
  constexpr std::size_t kMax = 40;
  std::string out = "'" + std::string(s.substr(0, kMax)) + (s.size() > kMax ? "...'" : "'");
  for (char& c : out)
    if (!std::isprint(static_cast<unsigned char>(c))) c = '?';
  return out;
}

TextReader::TextReader(const std::filesystem::path& path) : name_(path.string()) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot open file for reading", {name_, 0, "", -1});
  std::ostringstream buffer;
  buffer << in.rdbuf();
  text_ = buffer.str();
}

void TextReader::skip_space(bool cross_lines) {
  while (pos_ < text_.size()) {
    const char c = text_[pos_];
    if (is_space(c)) {
      ++pos_;
    } else if (c == '\n' && cross_lines) {
      ++pos_;
      ++line_;
    } else {
      return;
    }
  }
}

bool TextReader::at_end() {
  skip_space(true);
  return pos_ >= text_.size();
}

Token TextReader::token(const std::string& expected) {
  if (at_end()) fail(line_, "unexpected end of file: expected " + expected);
  const std::size_t start = pos_;
  while (pos_ < text_.size() && !is_space(text_[pos_]) && text_[pos_] != '\n') ++pos_;
  return {std::string_view(text_).substr(start, pos_ - start), line_};
}

Token TextReader::peek(const std::string& expected) {
  const std::size_t pos = pos_;
  const int line = line_;
  const Token t = token(expected);
  pos_ = pos;
  line_ = line;
  return t;
}

std::vector<Token> TextReader::line(const std::string& expected) {
  if (at_end()) fail(line_, "unexpected end of file: expected " + expected);
  return rest_of_line();
}

std::vector<Token> TextReader::rest_of_line() {
  skip_space(false);
  std::vector<Token> tokens;
  while (pos_ < text_.size() && text_[pos_] != '\n') {
    const std::size_t start = pos_;
    while (pos_ < text_.size() && !is_space(text_[pos_]) && text_[pos_] != '\n') ++pos_;
    tokens.push_back({std::string_view(text_).substr(start, pos_ - start), line_});
    skip_space(false);
  }
  if (pos_ < text_.size()) {
    ++pos_;
    ++line_;
  }
  return tokens;
}

Token TextReader::raw_line(const std::string& expected) {
  if (pos_ >= text_.size()) fail(line_, "unexpected end of file: expected " + expected);
  std::size_t end = text_.find('\n', pos_);
  if (end == std::string::npos) end = text_.size();
  Token t{std::string_view(text_).substr(pos_, end - pos_), line_};
  while (!t.text.empty() && t.text.back() == '\r') t.text.remove_suffix(1);
  pos_ = end;
  if (pos_ < text_.size()) {
    ++pos_;
    ++line_;
  }
  return t;
}

double TextReader::real(const Token& t, const std::string& what) const {
  std::string_view s = t.text;
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  double v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size())
    fail(t.line, "expected a number for " + what + ", got " + printable(t.text));
  if (!std::isfinite(v)) fail(t.line, what + " is not finite (" + printable(t.text) + ")");
  return v;
}

long TextReader::integer(const Token& t, const std::string& what) const {
  std::string_view s = t.text;
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  long v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size())
    fail(t.line, "expected an integer for " + what + ", got " + printable(t.text));
  return v;
}

long TextReader::count(const Token& t, const std::string& what) const {
  const long v = integer(t, what);
  if (v < 0) fail(t.line, what + " must be >= 0, got " + printable(t.text));
  // Every counted item takes at least two characters, so a count beyond the file size is corrupt.
  if (static_cast<std::size_t>(v) > text_.size()) fail(t.line, what + " " + printable(t.text) + " exceeds what the file can hold");
  return v;
}

void TextReader::fail(int line, const std::string& message, long element) const {
  throw Error(message, {name_, line, "", element});
}

}  // namespace tessera::mesh::detail
