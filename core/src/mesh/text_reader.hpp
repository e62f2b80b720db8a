// Private to the mesh readers: a whole-file ASCII reader that hands out tokens or lines with their
// 1-based line numbers and turns every failure into a tessera::Error located at file:line.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace tessera::mesh::detail {

struct Token {
  std::string_view text;
  int line = 0;
};

// `s` in single quotes, cut to 40 characters, non-printable bytes shown as '?': safe in a message.
std::string printable(std::string_view s);

class TextReader {
 public:
  explicit TextReader(const std::filesystem::path& path);

  // The next whitespace-separated token, crossing line ends; throws at end of file naming `expected`.
  Token token(const std::string& expected);
  // The next token without consuming it.
  Token peek(const std::string& expected);
  // The tokens of the next non-blank line (or the rest of the current one); throws at end of file naming `expected`.
  std::vector<Token> line(const std::string& expected);
  // The tokens left on the current line (possibly none), consuming its line end.
  std::vector<Token> rest_of_line();
  // The next physical line (possibly empty) without its line end; throws at end of file.
  Token raw_line(const std::string& expected);
  // Whether only whitespace remains.
  bool at_end();

  double real(const Token& t, const std::string& what) const;     // finite floating-point value
  long integer(const Token& t, const std::string& what) const;    // whole token is an integer
  long count(const Token& t, const std::string& what) const;      // integer >= 0

  [[noreturn]] void fail(int line, const std::string& message, long element = -1) const;
  const std::string& name() const { return name_; }
  int last_line() const { return line_; }

 private:
  void skip_space(bool cross_lines);

  std::string name_;
  std::string text_;
  std::size_t pos_ = 0;
  int line_ = 1;
};

}  // namespace tessera::mesh::detail
