#include <unistd.h>

#include <cstring>
#include <iostream>
#include <string>

#include "gptpolicy/bounded_read.hpp"
#include "gptpolicy/cli/commands.hpp"
#include "gptpolicy/protocol/catalog.hpp"
#include "gptpolicy/protocol/request.hpp"

namespace gptpolicy::cli {
namespace {

using nlohmann::json;

struct ValidateOptions {
  std::string embodiment = "bimanual";
  std::size_t max_bytes = protocol::ReplyLimits{}.max_bytes;
};

}  // namespace

void add_protocol_commands(CLI::App& app) {
  auto* proto = app.add_subcommand("protocol", "Tool catalog and model-reply validation");
  proto->require_subcommand(1);

  auto opts = std::make_shared<ValidateOptions>();
  auto* validate = proto->add_subcommand(
      "validate",
      "Read one model reply from stdin; print the normalized call (exit 0) or "
      "{\"error\", \"message\"} (exit 1)");
  validate->add_option("--embodiment", opts->embodiment, "bimanual or single")
      ->check(CLI::IsMember({"bimanual", "single"}))
      ->capture_default_str();
  validate->add_option("--max-bytes", opts->max_bytes, "Largest reply accepted, in bytes")
      ->capture_default_str();
  validate->callback([opts] {
    const auto& catalog =
        protocol::ToolCatalog::builtin(protocol::embodiment_from_string(opts->embodiment));
    protocol::ReplyLimits limits;
    limits.max_bytes = opts->max_bytes;
    // read(2) on the descriptor, not std::cin: at most max_bytes + 1 bytes leave stdin.
    const BoundedRead input = read_bounded(STDIN_FILENO, limits.max_bytes);
    if (input.error != 0 || input.interrupted) {
      std::cerr << "protocol validate: cannot read stdin: "
                << (input.interrupted ? "interrupted" : std::strerror(input.error)) << "\n";
      throw CLI::RuntimeError(2);
    }
    // Only limit + 1 bytes were read, so the reply's true length is unknown: say "more than".
    auto call =
        input.too_large
            ? Expected<protocol::ToolCall, protocol::Rejection>(unexpected(protocol::Rejection{
                  protocol::Reason::too_large,
                  "reply is longer than " + std::to_string(limits.max_bytes) + " bytes, the limit",
                  ""}))
            : protocol::normalize_reply(input.bytes, catalog, limits);
    if (!call) {
      json err = {{"error", protocol::to_string(call.error().reason)},
                  {"message", call.error().message}};
      if (!call.error().field.empty()) err["field"] = call.error().field;
      std::cout << err.dump() << "\n";
      throw CLI::RuntimeError(1);
    }
    std::cout << call->to_json().dump() << "\n";
  });

  auto embodiment = std::make_shared<std::string>("bimanual");
  auto* catalog_cmd =
      proto->add_subcommand("catalog", "Print the tool catalog as providers send it");
  catalog_cmd->add_option("--embodiment", *embodiment, "bimanual or single")
      ->check(CLI::IsMember({"bimanual", "single"}))
      ->capture_default_str();
  catalog_cmd->callback([embodiment] {
    const auto& catalog =
        protocol::ToolCatalog::builtin(protocol::embodiment_from_string(*embodiment));
    std::cout << catalog.to_json().dump(2) << "\n";
  });

  proto->add_subcommand("reasons", "List the rejection reason codes")->callback([] {
    for (auto r : protocol::all_reasons())
      std::cout << protocol::to_string(r) << "\t" << protocol::describe(r) << "\n";
  });
}

}  // namespace gptpolicy::cli
