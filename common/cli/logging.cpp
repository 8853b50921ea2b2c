#include "common/cli/logging.h"

#include <fmt/format.h>
#include <spdlog/pattern_formatter.h>
#include <spdlog/spdlog.h>

#include "common/io/proto_json.h"

#include <memory>

namespace ero {
namespace {

// %* in a pattern: the message as the inside of a JSON string.
class JsonMessage : public spdlog::custom_flag_formatter {
 public:
  void format(const spdlog::details::log_msg& msg, const std::tm&,
              spdlog::memory_buf_t& dest) override {
    // The JSON string literal every ERO file writes, without its quotes.
    const std::string quoted = JsonString(std::string_view(msg.payload.data(), msg.payload.size()));
    dest.append(quoted.data() + 1, quoted.data() + quoted.size() - 1);
  }
  std::unique_ptr<custom_flag_formatter> clone() const override {
    return std::make_unique<JsonMessage>();
  }
};

}  // namespace

Status ConfigureLogging(const std::string& binary, const std::string& format,
                        const std::string& level) {
  const spdlog::level::level_enum parsed = spdlog::level::from_str(level);
  // from_str gives off for any name it does not know.
  if (parsed == spdlog::level::off && level != "off") {
    return InvalidArgumentError(fmt::format(
        "--log-level: unknown level '{}' (choose trace, debug, info, warn, error, critical or off)",
        level));
  }
  if (format != "text" && format != "json") {
    return InvalidArgumentError(
        fmt::format("--log-format: unknown format '{}' (choose text or json)", format));
  }
  spdlog::set_level(parsed);
  if (format == "json") {
    auto formatter = std::make_unique<spdlog::pattern_formatter>(spdlog::pattern_time_type::utc);
    formatter->add_flag<JsonMessage>('*').set_pattern(
        fmt::format(R"({{"time": "%Y-%m-%dT%H:%M:%S.%eZ", "level": "%l", "logger": "{}", )"
                    R"("message": "%*"}})",
                    binary));
    spdlog::set_formatter(std::move(formatter));
  }
  return Status::Ok();
}

}  // namespace ero
