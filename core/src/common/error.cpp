#include "tessera/common/error.hpp"

#include <sstream>

namespace tessera {
namespace {

std::string render(const std::string& message, const ErrorContext& c) {
  std::ostringstream out;
  if (!c.file.empty()) {
    out << c.file;
    if (c.line > 0) out << ':' << c.line;
    out << ": ";
  }
  if (!c.field.empty()) out << "field '" << c.field << "': ";
  if (c.element >= 0) out << "element " << c.element << ": ";
  out << message;
  return out.str();
}

}  // namespace

Error::Error(const std::string& message, ErrorContext context)
    : std::runtime_error(render(message, context)), message_(message), context_(std::move(context)) {}

}  // namespace tessera
