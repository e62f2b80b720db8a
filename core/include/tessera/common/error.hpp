// tessera::Error — the one exception type of the toolkit.
//
// Every failure that a user can cause (a malformed mesh, a bad scene key, an inverted element, a NaN
// pose) is reported as an Error carrying where it happened: file, line, field and element index.
// what() renders all of it as "file:line: field 'key': element 12: message" so that a CLI tool can
// print it and exit, and a node can log it and keep running.
#pragma once

#include <stdexcept>
#include <string>

namespace tessera {

struct ErrorContext {
  std::string file;   // source file of the bad input (mesh, scene, bag), empty if none
  int line = 0;       // 1-based line in `file`, 0 if unknown
  std::string field;  // key or field name, e.g. "components.tissue.poisson_ratio"
  long element = -1;  // element / node / message index, -1 if not applicable
};

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message, ErrorContext context = {});

  const std::string& message() const noexcept { return message_; }
  const ErrorContext& context() const noexcept { return context_; }

 private:
  std::string message_;
  ErrorContext context_;
};

}  // namespace tessera
